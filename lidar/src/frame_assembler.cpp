#include "omnidp/lidar/frame_assembler.hpp"

#include <algorithm>
#include <stdexcept>

namespace omnidp::lidar {

void FrameAssemblerOptions::validate() const {
  if (frame_period_ns <= 0) throw std::invalid_argument("frame_period_ns must be positive");
  if (reorder_window_ns < 0) throw std::invalid_argument("reorder_window_ns must be >= 0");
  if (max_time_jump_ns <= frame_period_ns)
    throw std::invalid_argument("max_time_jump_ns must exceed frame_period_ns");
}

FrameAssembler::FrameAssembler(FrameAssemblerOptions options) : options_(options) {
  options_.validate();
}

FrameAssembler::Window& FrameAssembler::window_for(uint64_t start_ns) {
  auto it = std::lower_bound(pending_.begin(), pending_.end(), start_ns,
                             [](const Window& w, uint64_t s) { return w.frame.start_ns < s; });
  if (it != pending_.end() && it->frame.start_ns == start_ns) return *it;
  Window w;
  w.frame.start_ns = start_ns;
  w.frame.end_ns = start_ns + static_cast<uint64_t>(options_.frame_period_ns);
  return *pending_.insert(it, std::move(w));
}

void FrameAssembler::add(const LivoxHeader& header, const PointBuffer& points) {
  if (points.size() == 0) return;
  const uint64_t period = static_cast<uint64_t>(options_.frame_period_ns);
  const uint64_t first = points.t_ns.front();
  // A sensor clock that jumps (reboot, time sync) starts over rather than holding frames forever.
  if (started_) {
    const int64_t jump = static_cast<int64_t>(first) - static_cast<int64_t>(max_seen_ns_);
    if (jump > options_.max_time_jump_ns || jump < -options_.max_time_jump_ns) {
      flush();
      stats_.restarts++;
      started_ = false;
    }
  }
  if (!started_) {
    started_ = true;
    emitted_until_ns_ = first / period * period;
    max_seen_ns_ = first;
  }
  Window* current = nullptr;
  for (size_t i = 0; i < points.size(); ++i) {
    const uint64_t t = points.t_ns[i];
    if (t < emitted_until_ns_) {
      stats_.late_points++;
      continue;
    }
    const uint64_t start = t / period * period;
    if (!current || current->frame.start_ns != start) {
      current = &window_for(start);
      current->frame.packets++;
      current->udp_cnts.push_back(header.udp_cnt);
    }
    AssembledFrame& f = current->frame;
    f.points.xyz.insert(f.points.xyz.end(), points.xyz.begin() + 3 * i,
                        points.xyz.begin() + 3 * i + 3);
    f.points.t_ns.push_back(t);
    f.points.reflectivity.push_back(points.reflectivity[i]);
    f.last_point_ns = std::max(f.last_point_ns, t);
    max_seen_ns_ = std::max(max_seen_ns_, t);
  }
  if (max_seen_ns_ > static_cast<uint64_t>(options_.reorder_window_ns))
    emit_until(max_seen_ns_ - static_cast<uint64_t>(options_.reorder_window_ns));
}

void FrameAssembler::emit(Window& w) {
  // Packets of one window carry consecutive udp_cnt values; gaps are lost packets.
  auto& c = w.udp_cnts;
  std::sort(c.begin(), c.end());
  c.erase(std::unique(c.begin(), c.end()), c.end());
  uint32_t lost = 0;
  if (c.size() > 1) {
    // Largest circular gap is the outside of the window; the rest are losses.
    uint32_t largest = 0, total = 0;
    for (size_t i = 0; i < c.size(); ++i) {
      const uint16_t next = c[(i + 1) % c.size()];
      const uint32_t gap = static_cast<uint16_t>(next - c[i] - 1);
      largest = std::max(largest, gap);
      total += gap;
    }
    lost = total - largest;
  }
  w.frame.lost_packets = lost;
  stats_.lost_packets += lost;
  stats_.frames++;
  ready_.push_back(std::move(w.frame));
}

void FrameAssembler::emit_until(uint64_t boundary_ns) {
  while (!pending_.empty() && pending_.front().frame.end_ns <= boundary_ns) {
    emit(pending_.front());
    pending_.pop_front();
  }
  // Every window ending at or before the boundary is out (also those that got no point).
  const uint64_t period = static_cast<uint64_t>(options_.frame_period_ns);
  emitted_until_ns_ = std::max(emitted_until_ns_, boundary_ns / period * period);
}

void FrameAssembler::flush() {
  while (!pending_.empty()) {
    emitted_until_ns_ = std::max(emitted_until_ns_, pending_.front().frame.end_ns);
    emit(pending_.front());
    pending_.pop_front();
  }
}

std::vector<AssembledFrame> FrameAssembler::take_ready() {
  std::vector<AssembledFrame> out;
  out.swap(ready_);
  return out;
}

void ClockMapper::observe(uint64_t sensor_ns, int64_t host_ns) {
  if (restarts_at(sensor_ns)) {
    recent_.clear();  // the sensor's clock started again
    max_sensor_ns_ = 0;
    ++restarts_;
  }
  max_sensor_ns_ = std::max(max_sensor_ns_, sensor_ns);
  const int64_t offset = host_ns - static_cast<int64_t>(sensor_ns);
  while (!recent_.empty() && recent_.front().first < host_ns - window_ns_) recent_.pop_front();
  // Keep a monotone deque of candidates: the minimum is at the front.
  while (!recent_.empty() && recent_.back().second >= offset) recent_.pop_back();
  recent_.emplace_back(host_ns, offset);
  offset_ns_ = recent_.front().second;
  have_ = true;
}

}  // namespace omnidp::lidar
