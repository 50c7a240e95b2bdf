// omnidp view: a dataset (or one episode) in the browser — the episode list with validation
// findings, a 3D player of the LiDAR frames with the wrists, synchronized plots and the data-
// quality events on a timeline (docs/view.md). The same HTTPS server code as the WebXR page.
#include <unistd.h>

#include <cstdlib>
#include <iostream>
#include <memory>
#include <thread>

#include "commands.hpp"
#include "omnidp/browse/dataset_browser.hpp"
#include "omnidp/xr/webxr_server.hpp"

namespace omnidp::app {

namespace {

struct ViewConfig {
  std::string target;
  std::string listen = "127.0.0.1:8444";
  std::string cert_dir;
  bool open = false;
};

// Starts the desktop's browser on `url` (xdg-open, or $BROWSER), detached; false if none.
bool open_browser(const std::string& url) {
  std::string opener;
  if (const char* b = std::getenv("BROWSER"); b && *b)
    opener = b;
  else if (std::system("command -v xdg-open >/dev/null 2>&1") == 0)
    opener = "xdg-open";
  if (opener.empty()) return false;
  const pid_t pid = ::fork();
  if (pid < 0) return false;
  if (pid == 0) {
    ::setsid();
    ::execlp(opener.c_str(), opener.c_str(), url.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return true;
}

int run_view(const ViewConfig& cfg) {
  browse::DatasetBrowser browser(cfg.target);
  xr::WebXrServerOptions wo;
  parse_endpoint(cfg.listen, "--listen", wo.host, wo.port, true, 0);
  if (!cfg.cert_dir.empty()) wo.cert_dir = cfg.cert_dir;
  wo.page = std::string(browse::viewer_page());
  wo.handler = [&browser](const xr::http::Request& r) { return browser.answer(r); };
  xr::WebXrServer server(wo);
  server.on_event([](const std::string& e) { std::cerr << "omnidp view: " << e << "\n"; });
  if (!server.certificate().note.empty())
    std::cerr << "omnidp view: " << server.certificate().note << "\n";
  std::cerr << "omnidp view: " << cfg.target << " at " << server.url()
            << " (accept the certificate warning once); Ctrl-C to stop\n";
  std::cout << server.url() << std::endl;
  if (cfg.open && !open_browser(server.url()))
    std::cerr << "omnidp view: no browser to open here (no xdg-open, $BROWSER unset): open the "
                 "URL yourself\n";
  const auto& stop = stop_on_signals();
  while (!stop) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  return 0;
}

}  // namespace

Run add_view(CLI::App& app) {
  auto cfg = std::make_shared<ViewConfig>();
  auto* cmd = app.add_subcommand(
      "view",
      "Look at a dataset in the browser: episodes with their findings, a LiDAR frame player, "
      "plots and a timeline of data-quality events");
  cmd->add_option("target", cfg->target, "A dataset directory or one episode file")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_option("--listen", cfg->listen,
                  "HOST:PORT to serve on (HTTPS, a session token in the URL); 0 for any port")
      ->capture_default_str();
  cmd->add_option("--cert-dir", cfg->cert_dir,
                  "Where the self-signed TLS certificate lives (shared with omnidp teleop); "
                  "default ~/.config/omnidp/webxr");
  cmd->add_flag("--open", cfg->open, "Open the page in this desktop's browser");
  return [cfg]() { return run_view(*cfg); };
}

}  // namespace omnidp::app
