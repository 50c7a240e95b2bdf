#include "omnidp/inference/policy.hpp"

#include <cmath>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>

#include "omnidp/dataset/h5.hpp"

namespace omnidp::inference {

namespace {
namespace h5 = dataset::h5;
using Vec = Eigen::VectorXf;

struct Tensor {
  std::vector<hsize_t> shape;
  std::vector<float> data;
};

// Every dataset of the weight file, read as float32 (H5Ovisit2's callback: no exception leaves
// it; -1 stops the visit).
herr_t collect(hid_t loc, const char* name, const H5O_info_t* info, void* op) noexcept {
  if (info->type != H5O_TYPE_DATASET) return 0;
  try {
    h5::Handle d(H5Dopen2(loc, name, H5P_DEFAULT));
    if (!d.valid()) return -1;
    h5::Handle space(H5Dget_space(d));
    const int rank = space.valid() ? H5Sget_simple_extent_ndims(space) : -1;
    if (rank < 0) return -1;
    Tensor t;
    t.shape.resize(static_cast<size_t>(rank));
    H5Sget_simple_extent_dims(space, t.shape.data(), nullptr);
    hsize_t n = 1;
    for (hsize_t v : t.shape) n *= v;
    t.data.resize(n);
    if (n && H5Dread(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.data.data()) < 0)
      return -1;
    (*static_cast<std::map<std::string, Tensor>*>(op))[name] = std::move(t);
    return 0;
  } catch (const std::exception&) {  // a shape too large to hold
    return -1;
  }
}

// The weight file's JSON config attribute and its tensors; throws naming the file.
std::string read_weight_file(const std::string& file, std::map<std::string, Tensor>& tensors) {
  h5::quiet_errors();  // our messages say what failed; HDF5's stack would not
  h5::Handle f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid()) {
    H5Eclear2(H5E_DEFAULT);
    throw std::runtime_error(file + ": cannot open the weight file (not HDF5?)");
  }
  std::optional<std::string> config;
  try {
    config = h5::read_attr_string(f, "config");
  } catch (const std::exception&) {
    H5Eclear2(H5E_DEFAULT);
  }
  if (!config || config->empty())
    throw std::runtime_error(file + ": no 'config' attribute: not an omnidp policy weight file");
  if (H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_NATIVE, collect, &tensors, H5O_INFO_BASIC) < 0) {
    H5Eclear2(H5E_DEFAULT);
    throw std::runtime_error(file + ": reading the tensors failed (not float32 datasets?)");
  }
  return *config;
}

// mish(x) = x tanh(softplus(x)) = x n / (n + 2) with n = e^x (e^x + 2): one exp, vectorised.
// Beyond x = 20 the factor is 1 to float precision (as torch's softplus threshold).
template <typename Derived>
typename Derived::PlainObject mish(const Eigen::ArrayBase<Derived>& x) {
  const typename Derived::PlainObject e = x.min(20.f).exp();  // evaluated once, not per use
  const typename Derived::PlainObject n = e * (e + 2.f);
  return x * n / (n + 2.f);
}

struct Linear {
  Matrix w;  // out × in
  Vec b;
  Vec operator()(const Vec& x) const { return w * x + b; }
  Matrix rows(const Matrix& x) const {  // x: N × in -> N × out
    Matrix y = x * w.transpose();
    y.rowwise() += b.transpose();
    return y;
  }
};

struct LayerNorm {
  Vec g, b;
  void rows(Matrix& x) const {
    const Vec mean = x.rowwise().mean();
    x.colwise() -= mean;
    const Vec inv = (x.array().square().rowwise().mean() + 1e-5f).rsqrt();
    x.array().colwise() *= inv.array();
    x.array().rowwise() *= g.transpose().array();
    x.array().rowwise() += b.transpose().array();
  }
};

struct Conv1d {           // channels × time
  std::vector<Matrix> w;  // per tap: out × in
  Vec b;
  int pad = 0;
  Matrix operator()(const Matrix& x) const {
    const Eigen::Index h = x.cols(), k = static_cast<Eigen::Index>(w.size());
    Matrix xp = Matrix::Zero(x.rows(), h + 2 * pad);
    xp.middleCols(pad, h) = x;
    Matrix out = b.replicate(1, h);
    for (Eigen::Index j = 0; j < k; ++j) out.noalias() += w[j] * xp.middleCols(j, h);
    return out;
  }
};

struct ConvTranspose1d {  // kernel 4, stride 2, padding 1: length doubles
  std::vector<Matrix> w;  // per tap: out × in
  Vec b;
  Matrix operator()(const Matrix& x) const {
    const Eigen::Index l = x.cols();
    Matrix out = b.replicate(1, 2 * l);
    for (Eigen::Index i = 0; i < l; ++i)
      for (Eigen::Index k = 0; k < 4; ++k) {
        const Eigen::Index j = 2 * i - 1 + k;
        if (j >= 0 && j < 2 * l) out.col(j).noalias() += w[k] * x.col(i);
      }
    return out;
  }
};

struct GroupNorm {
  int groups = 8;
  Vec g, b;
  void operator()(Matrix& x) const {
    const Eigen::Index per = x.rows() / groups;
    for (int q = 0; q < groups; ++q) {
      auto blk = x.middleRows(q * per, per);
      const float mean = blk.mean();
      const float var = (blk.array() - mean).square().mean();
      blk = ((blk.array() - mean) / std::sqrt(var + 1e-5f)).matrix();
    }
    x.array().colwise() *= g.array();
    x.array().colwise() += b.array();
  }
};

struct ConvBlock {
  Conv1d conv;
  GroupNorm norm;
  Matrix operator()(const Matrix& x) const {
    Matrix y = conv(x);
    norm(y);
    return mish(y.array()).matrix();
  }
};

struct ResBlock {
  ConvBlock block0, block1;
  Linear cond;
  bool has_residual = false;
  Conv1d residual;
  Matrix operator()(const Matrix& x, const Vec& c) const {
    Matrix out = block0(x);
    const Vec sb = cond(mish(c.array()).matrix());
    const Eigen::Index n = out.rows();
    out.array().colwise() *= sb.head(n).array();
    out.array().colwise() += sb.tail(n).array();
    out = block1(out);
    out += has_residual ? residual(x) : x;
    return out;
  }
};

struct Level {
  ResBlock res0, res1;
  bool has_conv = false, transpose = false;
  Conv1d down;
  ConvTranspose1d up;
};
}  // namespace

struct Policy::Impl {
  PolicyConfig c;
  std::map<std::string, Tensor> t;
  std::string file;
  // encoder
  std::vector<Linear> stage;
  std::vector<LayerNorm> stage_norm;
  Linear project, att_hidden, att_logit;
  LayerNorm out_norm;
  // U-Net
  Linear fc1, fc2;
  std::vector<Level> down, up;
  std::vector<ResBlock> mid;
  ConvBlock final_block;
  Conv1d final_conv;
  Vec action_min, action_max;
  std::vector<double> alphas_cumprod;
  size_t parameters = 0;

  const Tensor& get(const std::string& name, std::vector<hsize_t> shape) {
    const auto it = t.find(name);
    if (it == t.end()) throw std::runtime_error(file + ": tensor '" + name + "' is missing");
    if (!shape.empty() && it->second.shape != shape) {
      std::string s;
      for (auto v : it->second.shape) s += std::to_string(v) + " ";
      throw std::runtime_error(file + ": tensor '" + name + "' has shape [" + s +
                               "], config expects otherwise");
    }
    parameters += it->second.data.size();
    return it->second;
  }
  Vec vec(const std::string& name, hsize_t n) {
    const auto& x = get(name, {n});
    return Eigen::Map<const Vec>(x.data.data(), static_cast<Eigen::Index>(n));
  }
  Linear linear(const std::string& p, hsize_t in, hsize_t out) {
    const auto& w = get(p + "/weight", {out, in});
    return {Eigen::Map<const Matrix>(w.data.data(), static_cast<Eigen::Index>(out),
                                     static_cast<Eigen::Index>(in)),
            vec(p + "/bias", out)};
  }
  LayerNorm layer_norm(const std::string& p, hsize_t n) {
    return {vec(p + "/weight", n), vec(p + "/bias", n)};
  }
  Conv1d conv(const std::string& p, hsize_t in, hsize_t out, hsize_t k) {
    const auto& w = get(p + "/weight", {out, in, k});
    Conv1d conv1d;
    conv1d.pad = static_cast<int>(k / 2);
    for (hsize_t j = 0; j < k; ++j) {
      Matrix tap(out, in);
      for (hsize_t o = 0; o < out; ++o)
        for (hsize_t i = 0; i < in; ++i) tap(o, i) = w.data[(o * in + i) * k + j];
      conv1d.w.push_back(tap);
    }
    conv1d.b = vec(p + "/bias", out);
    return conv1d;
  }
  ConvTranspose1d conv_transpose(const std::string& p, hsize_t ch) {
    const auto& w = get(p + "/weight", {ch, ch, 4});  // [in, out, k]
    ConvTranspose1d transposed;
    for (hsize_t j = 0; j < 4; ++j) {
      Matrix tap(ch, ch);
      for (hsize_t i = 0; i < ch; ++i)
        for (hsize_t o = 0; o < ch; ++o) tap(o, i) = w.data[(i * ch + o) * 4 + j];
      transposed.w.push_back(tap);
    }
    transposed.b = vec(p + "/bias", ch);
    return transposed;
  }
  ConvBlock conv_block(const std::string& p, hsize_t in, hsize_t out) {
    return {conv(p + "/conv", in, out, static_cast<hsize_t>(c.kernel_size)),
            {c.n_groups, vec(p + "/norm/weight", out), vec(p + "/norm/bias", out)}};
  }
  ResBlock res_block(const std::string& p, hsize_t in, hsize_t out, hsize_t cond_dim) {
    ResBlock r;
    r.block0 = conv_block(p + "/block0", in, out);
    r.block1 = conv_block(p + "/block1", out, out);
    r.cond = linear(p + "/cond", cond_dim, 2 * out);
    if (in != out) {
      r.has_residual = true;
      r.residual = conv(p + "/residual", in, out, 1);
    }
    return r;
  }

  Vec step_embedding(int step) const {
    const int half = c.step_embed_dim / 2;
    const double e = std::log(10000.0) / (half - 1);
    Vec emb(c.step_embed_dim);
    for (int j = 0; j < half; ++j) {
      const float f = static_cast<float>(std::exp(static_cast<float>(j) * static_cast<float>(-e)));
      const float a = static_cast<float>(step) * f;
      emb[j] = std::sin(a);
      emb[half + j] = std::cos(a);
    }
    const Vec h = mish(fc1(emb).array()).matrix();
    return fc2(h);
  }
};

namespace {

// The weight file's `config` attribute (PolicyConfig), every setting range-checked before a
// tensor is read: a number that is not an integer, out of range, or inconsistent with another
// setting is refused naming the setting (what the tensors fix — widths, kernel — is checked
// against their shapes as they load).
PolicyConfig parse_config(const std::string& file, const std::string& text) {
  const auto fail = [&](const std::string& what) {
    return std::runtime_error(file + ": config: " + what);
  };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw fail(e.what());
  }
  if (!j.is_object()) throw fail("not a JSON object");
  const auto field = [&](const char* name) -> const nlohmann::json& {
    const auto it = j.find(name);
    if (it == j.end()) throw fail(std::string("'") + name + "' is missing");
    return *it;
  };
  const auto integer = [&](const nlohmann::json& v, const std::string& name, int64_t lo,
                           int64_t hi) {
    // An unsigned JSON number above int64's range is out of range too, never wrapped.
    const bool whole =
        v.is_number_integer() &&
        (!v.is_number_unsigned() || v.get<uint64_t>() <= static_cast<uint64_t>(INT64_MAX));
    if (!whole || v.get<int64_t>() < lo || v.get<int64_t>() > hi)
      throw fail("'" + name + "' must be an integer in [" + std::to_string(lo) + ", " +
                 std::to_string(hi) + "], not " + v.dump());
    return static_cast<int>(v.get<int64_t>());
  };
  const auto setting = [&](const char* name, int64_t lo, int64_t hi) {
    return integer(field(name), name, lo, hi);
  };
  const auto widths = [&](const char* name) {
    const nlohmann::json& v = field(name);
    if (!v.is_array() || v.empty() || v.size() > 16)
      throw fail(std::string("'") + name + "' must be a list of 1 to 16 widths, not " + v.dump());
    std::vector<int> out;
    for (size_t i = 0; i < v.size(); ++i)
      out.push_back(integer(v[i], std::string(name) + "[" + std::to_string(i) + "]", 1, 4096));
    return out;
  };
  const auto flag = [&](const char* name) {
    const nlohmann::json& v = field(name);
    if (!v.is_boolean()) throw fail(std::string("'") + name + "' must be true or false");
    return v.get<bool>();
  };
  constexpr int kMaxWidth = 4096;
  PolicyConfig c;
  c.frames = setting("frames", 1, 64);
  c.points = setting("points", 1, 65536);
  if (c.frames * c.points > 64 * 4096)
    throw fail("frames x points = " + std::to_string(int64_t{c.frames} * c.points) +
               " is over 262144 points per observation");
  c.stage_dims = widths("stage_dims");
  c.feature_dim = setting("feature_dim", 1, kMaxWidth);
  c.attention_hidden = setting("attention_hidden", 1, kMaxWidth);
  c.attention_uses_feature = flag("attention_uses_feature");
  c.state_dim = setting("state_dim", 1, kMaxWidth);
  c.action_dim = setting("action_dim", 1, kMaxWidth);
  c.horizon = setting("horizon", 1, 1024);
  c.step_embed_dim = setting("step_embed_dim", 4, kMaxWidth);
  if (c.step_embed_dim % 2 != 0)
    throw fail("'step_embed_dim' must be even (sin and cos halves), not " +
               std::to_string(c.step_embed_dim));
  c.down_dims = widths("down_dims");
  c.kernel_size = setting("kernel_size", 1, 31);
  if (c.kernel_size % 2 == 0)
    throw fail("'kernel_size' must be odd (the convolution keeps the length), not " +
               std::to_string(c.kernel_size));
  c.n_groups = setting("n_groups", 1, kMaxWidth);
  for (size_t i = 0; i < c.down_dims.size(); ++i)  // every GroupNorm is over a U-Net width
    if (c.down_dims[i] % c.n_groups != 0)
      throw fail("'n_groups' " + std::to_string(c.n_groups) + " does not divide down_dims[" +
                 std::to_string(i) + "] = " + std::to_string(c.down_dims[i]));
  // The U-Net halves the length at every level but the last and doubles it back.
  const int halvings = static_cast<int>(c.down_dims.size()) - 1;
  if (halvings > 10 || c.horizon % (1 << halvings) != 0)
    throw fail("'horizon' " + std::to_string(c.horizon) + " must be a multiple of 2^" +
               std::to_string(halvings) + " (one halving per level of down_dims but the last)");
  c.train_timesteps = setting("train_timesteps", 1, 10000);
  c.inference_steps = setting("inference_steps", 1, c.train_timesteps);
  const nlohmann::json& prediction = field("prediction_type");
  if (prediction != "epsilon" && prediction != "sample")
    throw fail("'prediction_type' must be \"epsilon\" or \"sample\", not " + prediction.dump());
  c.predict_epsilon = prediction == "epsilon";
  c.clip_sample = flag("clip_sample");
  const auto encoder = j.find("encoder");  // files written before it: tap
  if (encoder != j.end() && *encoder != "tap" && *encoder != "maxpool")
    throw fail("'encoder' must be \"tap\" or \"maxpool\", not " + encoder->dump());
  c.max_pooling = encoder != j.end() && *encoder == "maxpool";
  const auto layout = j.find("action_layout");  // files written before it: none given
  if (layout != j.end()) {
    if (*layout != "upper" && *layout != "upper,loco_velocity,loco_height")
      throw fail("'action_layout' must be \"upper\" or \"upper,loco_velocity,loco_height\", not " +
                 layout->dump());
    c.action_loco = *layout != "upper";
    const int width = action_columns(c.action_loco);
    if (c.action_dim != width)
      throw fail("'action_dim' " + std::to_string(c.action_dim) + " is not the " +
                 std::to_string(width) + " columns of 'action_layout' " + layout->dump());
  }
  return c;
}

}  // namespace

Policy::Policy() : impl_(std::make_unique<Impl>()) {}
Policy::~Policy() = default;
Policy::Policy(Policy&&) noexcept = default;
Policy& Policy::operator=(Policy&&) noexcept = default;
const PolicyConfig& Policy::config() const { return impl_->c; }
size_t Policy::parameters() const { return impl_->parameters; }

Policy Policy::load(const std::filesystem::path& path) {
  Policy p;
  Impl& m = *p.impl_;
  m.file = path.string();
  const std::string config_text = read_weight_file(m.file, m.t);
  m.c = parse_config(m.file, config_text);
  const PolicyConfig& c = m.c;
  hsize_t prev = 3;
  for (size_t i = 0; i < c.stage_dims.size(); ++i) {
    const std::string s = "encoder/stages/" + std::to_string(i);
    const hsize_t d = static_cast<hsize_t>(c.stage_dims[i]);
    m.stage.push_back(m.linear(s + "/linear", i == 0 ? prev : 2 * prev, d));
    m.stage_norm.push_back(m.layer_norm(s + "/norm", d));
    prev = d;
  }
  const hsize_t fd = static_cast<hsize_t>(c.feature_dim);
  m.project = m.linear("encoder/project", prev, fd);
  if (!c.max_pooling) {
    m.att_hidden = m.linear("encoder/attention/hidden", c.attention_uses_feature ? fd + 1 : 1,
                            static_cast<hsize_t>(c.attention_hidden));
    m.att_logit = m.linear("encoder/attention/logit", static_cast<hsize_t>(c.attention_hidden), 1);
  }
  m.out_norm = m.layer_norm("encoder/out_norm", fd);
  const hsize_t dsed = static_cast<hsize_t>(c.step_embed_dim);
  m.fc1 = m.linear("unet/step_embed/fc1", dsed, 4 * dsed);
  m.fc2 = m.linear("unet/step_embed/fc2", 4 * dsed, dsed);
  const hsize_t cond = dsed + fd + static_cast<hsize_t>(c.state_dim);
  std::vector<hsize_t> dims{static_cast<hsize_t>(c.action_dim)};
  for (int d : c.down_dims) dims.push_back(static_cast<hsize_t>(d));
  const size_t levels = dims.size() - 1;
  for (size_t i = 0; i < levels; ++i) {
    const std::string prefix = "unet/down/" + std::to_string(i);
    Level l;
    l.res0 = m.res_block(prefix + "/res0", dims[i], dims[i + 1], cond);
    l.res1 = m.res_block(prefix + "/res1", dims[i + 1], dims[i + 1], cond);
    if (i + 1 < levels) {
      l.has_conv = true;
      Conv1d dc = m.conv(prefix + "/sample", dims[i + 1], dims[i + 1], 3);
      dc.pad = 1;
      l.down = dc;
    }
    m.down.push_back(std::move(l));
  }
  for (int i = 0; i < 2; ++i)
    m.mid.push_back(m.res_block("unet/mid/" + std::to_string(i), dims.back(), dims.back(), cond));
  for (size_t i = 0; i + 1 < levels; ++i) {  // reversed(in_out[1:])
    const size_t lvl = levels - 1 - i;       // pair (dims[lvl], dims[lvl + 1])
    const std::string prefix = "unet/up/" + std::to_string(i);
    Level l;
    l.res0 = m.res_block(prefix + "/res0", 2 * dims[lvl + 1], dims[lvl], cond);
    l.res1 = m.res_block(prefix + "/res1", dims[lvl], dims[lvl], cond);
    if (i < levels - 1) {  // python: last = i >= len(in_out) - 1
      l.has_conv = true;
      l.transpose = true;
      l.up = m.conv_transpose(prefix + "/sample", dims[lvl]);
    }
    m.up.push_back(std::move(l));
  }
  m.final_block = m.conv_block("unet/final_block", dims[1], dims[1]);
  m.final_conv = m.conv("unet/final_conv", dims[1], static_cast<hsize_t>(c.action_dim), 1);
  m.action_min = m.vec("action_min", static_cast<hsize_t>(c.action_dim));
  m.action_max = m.vec("action_max", static_cast<hsize_t>(c.action_dim));
  // Squared-cosine schedule, as the reference.
  double prod = 1.0;
  auto alpha_bar = [](double t) { return std::pow(std::cos((t + 0.008) / 1.008 * M_PI / 2), 2); };
  for (int i = 0; i < c.train_timesteps; ++i) {
    const double beta = std::min(1 - alpha_bar((i + 1.0) / c.train_timesteps) /
                                         alpha_bar(static_cast<double>(i) / c.train_timesteps),
                                 0.999);
    prod *= 1 - beta;
    m.alphas_cumprod.push_back(prod);
  }
  m.t.clear();
  return p;
}

Eigen::VectorXf Policy::global_cond(const Matrix& points, std::span<const float> state) const {
  const Impl& m = *impl_;
  const PolicyConfig& c = m.c;
  const Eigen::Index n = points.rows();
  if (points.cols() != 3 || n != static_cast<Eigen::Index>(c.frames) * c.points)
    throw std::invalid_argument("policy: points must be (frames * points) x 3 = " +
                                std::to_string(c.frames * c.points) + " x 3");
  if (state.size() != static_cast<size_t>(c.state_dim))
    throw std::invalid_argument("policy: state must have " + std::to_string(c.state_dim) +
                                " values");
  Matrix x = points;
  for (size_t i = 0; i < m.stage.size(); ++i) {
    if (i > 0) {  // pooling across stages
      const Eigen::RowVectorXf mx = x.colwise().maxCoeff();
      Matrix cat(n, 2 * x.cols());
      cat.leftCols(x.cols()) = x;
      cat.rightCols(x.cols()) = mx.replicate(n, 1);
      x = std::move(cat);
    }
    x = m.stage[i].rows(x);
    m.stage_norm[i].rows(x);
    x = x.cwiseMax(0.f);
  }
  const Matrix f = m.project.rows(x);
  Eigen::VectorXf out(c.feature_dim + c.state_dim);
  for (int i = 0; i < c.state_dim; ++i) out[c.feature_dim + i] = state[i];
  if (c.max_pooling) {
    Matrix g = f.colwise().maxCoeff();
    m.out_norm.rows(g);
    out.head(c.feature_dim) = g.row(0).transpose();
    return out;
  }
  // Time-Aware Attention Pooling: each point's age (newest frame 0, oldest 1) -> logit.
  // hidden = W [f, age] + b, with W split into its feature columns and its age column.
  const Linear& ah = m.att_hidden;
  const Eigen::Index fc = c.attention_uses_feature ? f.cols() : 0;
  Matrix h = fc ? Matrix(f * ah.w.leftCols(fc).transpose()) : Matrix::Zero(n, ah.w.rows());
  h.rowwise() += ah.b.transpose();
  const Eigen::RowVectorXf age_w = ah.w.col(fc).transpose();
  for (Eigen::Index i = 0; i < n; ++i) {
    const int k = static_cast<int>(i / c.points);
    const float age = c.frames > 1
                          ? static_cast<float>(c.frames - 1 - k) / static_cast<float>(c.frames - 1)
                          : 0.f;
    if (age != 0.f) h.row(i) += age * age_w;
  }
  h = h.cwiseMax(0.f);
  const Eigen::VectorXf logits = (h * m.att_logit.w.transpose()).col(0).array() + m.att_logit.b[0];
  const float mx = logits.maxCoeff();
  const Eigen::VectorXf w = (logits.array() - mx).exp();
  Matrix g = (w.transpose() * f) / w.sum();
  m.out_norm.rows(g);
  out.head(c.feature_dim) = g.row(0).transpose();
  return out;
}

Matrix Policy::denoise(const Matrix& x_in, int t, const Eigen::VectorXf& global) const {
  const Impl& m = *impl_;
  Eigen::VectorXf cond(m.c.step_embed_dim + global.size());
  cond << m.step_embedding(t), global;
  Matrix x = x_in.transpose();  // channels × time
  std::vector<Matrix> skips;
  for (const Level& l : m.down) {
    x = l.res1(l.res0(x, cond), cond);
    skips.push_back(x);
    if (l.has_conv) {
      const Matrix full = l.down(x);  // stride 2 = every other column of the stride-1 result
      Matrix half(full.rows(), (full.cols() + 1) / 2);
      for (Eigen::Index j = 0; j < half.cols(); ++j) half.col(j) = full.col(2 * j);
      x = std::move(half);
    }
  }
  for (const ResBlock& r : m.mid) x = r(x, cond);
  for (const Level& l : m.up) {
    Matrix cat(x.rows() + skips.back().rows(), x.cols());
    cat.topRows(x.rows()) = x;
    cat.bottomRows(skips.back().rows()) = skips.back();
    skips.pop_back();
    x = l.res1(l.res0(cat, cond), cond);
    if (l.has_conv) x = l.up(x);
  }
  x = m.final_conv(m.final_block(x));
  return x.transpose();
}

Matrix Policy::sample(const Matrix& points, std::span<const float> state,
                      const Matrix& noise) const {
  const Impl& m = *impl_;
  const PolicyConfig& c = m.c;
  if (noise.rows() != c.horizon || noise.cols() != c.action_dim)
    throw std::invalid_argument("policy: noise must be horizon x action_dim");
  const Eigen::VectorXf g = global_cond(points, state);
  const int ratio = c.train_timesteps / c.inference_steps;
  Matrix x = noise;
  for (int s = c.inference_steps - 1; s >= 0; --s) {
    const int t = s * ratio;
    const Matrix out = denoise(x, t, g);
    const double a_t = m.alphas_cumprod[t];
    const double a_prev = t - ratio >= 0 ? m.alphas_cumprod[t - ratio] : 1.0;
    const float sa = static_cast<float>(std::sqrt(a_t)),
                sb = static_cast<float>(std::sqrt(1 - a_t));
    Matrix x0 = c.predict_epsilon ? Matrix((x - sb * out) / sa) : out;
    if (c.clip_sample) x0 = x0.cwiseMax(-1.f).cwiseMin(1.f);
    const Matrix eps = (x - sa * x0) / sb;
    x = static_cast<float>(std::sqrt(a_prev)) * x0 +
        static_cast<float>(std::sqrt(1 - a_prev)) * eps;
  }
  Matrix actions(x.rows(), x.cols());
  for (Eigen::Index r = 0; r < x.rows(); ++r)
    actions.row(r) =
        ((x.row(r).array() + 1.f) / 2.f * (m.action_max - m.action_min).transpose().array() +
         m.action_min.transpose().array())
            .matrix();
  return actions;
}

}  // namespace omnidp::inference
