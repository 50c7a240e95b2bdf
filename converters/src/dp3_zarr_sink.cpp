// dp3-zarr: the DP3 / iDP3 ReplayBuffer layout (docs/converters.md). Point clouds are the bulk:
// copied chunk for chunk as stored when every episode allows it (HDF5 shuffle + zstd = numcodecs
// Shuffle + Zstd), else one worker task per zarr chunk decodes the stored frames, keeps P points
// and compresses with Blosc.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>

#include "export_sink.hpp"
#include "omnidp/converters/zarr_array.hpp"
#include "omnidp/dataset/errors.hpp"
#include "omnidp/dataset/point_chunk_locator.hpp"

namespace omnidp::converters::detail {

namespace {

// A few worker threads with a bounded backlog; the first error is rethrown by wait().
class Workers {
 public:
  explicit Workers(int n) {
    for (int i = 0; i < n; ++i) threads_.emplace_back([this] { loop(); });
    limit_ = static_cast<size_t>(2 * n);
  }
  ~Workers() {
    {
      std::lock_guard lock(m_);
      quit_ = true;
    }
    cv_.notify_all();
    for (auto& t : threads_) t.join();
  }
  void submit(std::function<void()> task) {
    std::unique_lock lock(m_);
    space_.wait(lock, [&] { return tasks_.size() < limit_ || error_; });
    if (error_) std::rethrow_exception(error_);
    tasks_.push_back(std::move(task));
    cv_.notify_one();
  }
  void wait() {
    std::unique_lock lock(m_);
    done_.wait(lock, [&] { return (tasks_.empty() && running_ == 0) || error_; });
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void loop() {
    std::unique_lock lock(m_);
    for (;;) {
      cv_.wait(lock, [&] { return quit_ || !tasks_.empty(); });
      if (tasks_.empty()) return;
      auto task = std::move(tasks_.front());
      tasks_.pop_front();
      ++running_;
      space_.notify_one();
      lock.unlock();
      try {
        task();
      } catch (...) {
        std::lock_guard g(m_);
        if (!error_) error_ = std::current_exception();
      }
      lock.lock();
      --running_;
      done_.notify_all();
      space_.notify_all();
    }
  }
  std::mutex m_;
  std::condition_variable cv_, space_, done_;
  std::deque<std::function<void()>> tasks_;
  std::vector<std::thread> threads_;
  size_t limit_ = 2, running_ = 0;
  bool quit_ = false;
  std::exception_ptr error_;
};

constexpr int kStoredPoints = 4096;  // frames stored as float32 chunks of this many points

class Dp3ZarrSink final : public ExportSink {
 public:
  Dp3ZarrSink(const std::filesystem::path& root, const ExportLayout& layout, const ExportOptions& o,
              int jobs)
      : P_(layout.points),
        groups_(make_groups(root)),
        copy_(layout.copy_point_chunks),
        clevel_(o.clevel),
        pc_(root / "data" / "point_cloud",
            point_options(o, layout.copy_point_chunks, static_cast<uint64_t>(P_))),
        state_(root / "data" / "state",
               zarr(o, ZarrDtype::kFloat32, {static_cast<uint64_t>(layout.state_dim)})),
        action_(root / "data" / "action",
                zarr(o, ZarrDtype::kFloat32, {static_cast<uint64_t>(layout.action_dim)})),
        ends_(root / "meta" / "episode_ends", zarr(o, ZarrDtype::kInt64, {})),
        workers_(jobs),
        batch_(std::make_shared<Batch>()) {
    if (layout.image != CloudImageKind::kNone) {
      const auto n = static_cast<uint64_t>(layout.image_size);
      // As DP3's convert_real_robot_data.py stores img: uint8 [N, H, W, 3], Blosc zstd 3.
      ZarrArrayOptions io = zarr(o, ZarrDtype::kUint8, {n, n, 3});
      io.cname = "zstd";
      io.clevel = 3;
      img_.emplace(root / "data" / "img", io);
    }
  }

  bool wants_qvel() const override { return false; }

  void write(const Sequence& s) override {
    if (img_ && s.frames > 0) img_->append(s.images.data(), static_cast<uint64_t>(s.frames));
    if (copy_)
      copy_chunks(s);
    else
      batch_frames(s);
    const std::vector<float> s32(s.state.begin(), s.state.end()),
        a32(s.action.begin(), s.action.end());
    state_.append(s32.data(), static_cast<uint64_t>(s.frames));
    action_.append(a32.data(), static_cast<uint64_t>(s.frames));
    end_ += s.frames;
    ends_.append(&end_, 1);
  }

  // The sequence's frames into zarr-chunk batches for the workers to recompress.
  void batch_frames(const Sequence& s) {
    const dataset::EpisodeReader& r = s.episode;
    const int ppf = r.attributes().points_per_frame;
    const bool fast = r.fast_point_chunks() && ppf == kStoredPoints;
    xyz_.resize(static_cast<size_t>(ppf) * 3);
    for (int64_t k = s.first_frame; k < s.first_frame + s.frames; ++k) {
      if (fast) {
        batch_->stored.push_back(r.read_point_chunk(k));
        batch_->is_stored.push_back(true);
        batch_->offset.push_back(0);
      } else {
        r.read_points(k, xyz_);
        batch_->offset.push_back(batch_->decoded.size());
        batch_->decoded.insert(batch_->decoded.end(), xyz_.begin(),
                               xyz_.begin() + static_cast<long>(P_) * 3);
        batch_->is_stored.push_back(false);
      }
      if (++frames_in_batch_ == pc_.chunk_rows()) flush();
    }
  }

  void report(ExportResult& r) const override {
    if (!locator_problem_.empty())
      r.warnings.push_back("point chunks read through HDF5, not copied file to file: " +
                           locator_problem_);
  }

  uint64_t finish() override {
    locator_.reset();
    flush();
    workers_.wait();
    pc_.finish(end_);
    state_.finish();
    action_.finish();
    ends_.finish();
    if (img_) img_->finish();
    return pc_.bytes_written() + state_.bytes_written() + action_.bytes_written() +
           ends_.bytes_written() + (img_ ? img_->bytes_written() : 0);
  }

 private:
  // Frames of one zarr chunk: stored chunks decoded by the worker, or points read through HDF5
  // (scale-offset files, other point counts).
  struct Batch {
    std::vector<dataset::StoredPointChunk> stored;
    std::vector<float> decoded;
    std::vector<bool> is_stored;
    std::vector<size_t> offset;
  };

  static bool make_groups(const std::filesystem::path& root) {
    write_zarr_group(root);
    write_zarr_group(root / "data");
    write_zarr_group(root / "meta");
    return true;
  }
  // Copied chunks: one frame each, as the episode stores them.
  static ZarrArrayOptions point_options(const ExportOptions& o, bool copy, uint64_t points) {
    ZarrArrayOptions z = zarr(o, ZarrDtype::kFloat32, {points, 3});
    if (copy) {
      z.shuffle_zstd = true;
      z.chunk_rows = 1;
    }
    return z;
  }
  static ZarrArrayOptions zarr(const ExportOptions& o, ZarrDtype t, std::vector<uint64_t> row) {
    ZarrArrayOptions z;
    z.dtype = t;
    z.row_shape = std::move(row);
    z.cname = o.compressor;
    z.clevel = o.clevel;
    return z;
  }

  // Chunks of the sequence copied into the zarr array by the workers, kCopyBatch a task: located
  // here (HDF5 stays on this thread; PointChunkLocator), copied file to file in the kernel. A
  // chunk whose filters were skipped when it was written, or that cannot be located, is read
  // here and encoded (shuffle_zstd_frame) on the worker.
  void copy_chunks(const Sequence& s) {
    constexpr size_t kCopyBatch = 32;
    const dataset::EpisodeReader& r = s.episode;
    const size_t floats = static_cast<size_t>(r.attributes().points_per_frame) * 3;
    if (r.path() != locator_path_) {  // one per episode (a silence cuts it into sequences)
      locator_.reset();
      locator_path_ = r.path();
      try {
        locator_.emplace(r.path());
      } catch (const std::exception& e) {
        // Read through HDF5 instead (below): slower, the same bytes; said in the summary.
        if (locator_problem_.empty()) locator_problem_ = e.what();
      }
    }
    struct Item {
      uint64_t index;
      dataset::PointChunkLocation where;  // size 0: `bytes` instead
      dataset::StoredPointChunk bytes;
    };
    auto batch = std::make_shared<std::vector<Item>>();
    auto submit = [&] {
      if (batch->empty()) return;
      workers_.submit([&pc = pc_, b = std::move(batch), file = r.path(), floats, level = clevel_] {
        int fd = -1;
        try {
          for (auto& it : *b) {
            if (it.where.size > 0) {
              if (fd < 0) fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
              if (fd < 0) {
                const int e = errno;
                throw std::runtime_error(file.string() + ": cannot open: " + std::strerror(e));
              }
              pc.copy_encoded_chunk(it.index, fd, it.where.offset, it.where.size);
            } else if (it.bytes.filter_mask == 0) {
              pc.write_encoded_chunk(it.index, it.bytes.bytes.data(), it.bytes.bytes.size());
            } else {
              const auto enc = dataset::shuffle_zstd_frame(std::move(it.bytes), floats, level);
              pc.write_encoded_chunk(it.index, enc.data(), enc.size());
            }
          }
        } catch (...) {
          if (fd >= 0) ::close(fd);
          throw;
        }
        if (fd >= 0) ::close(fd);
      });
      batch = std::make_shared<std::vector<Item>>();
    };
    for (int64_t k = s.first_frame; k < s.first_frame + s.frames; ++k) {
      Item it{chunk_index_++, {}, {}};
      if (locator_) {
        try {
          it.where = locator_->locate(k);
        } catch (const dataset::FormatError&) {
          it.where = {};  // read_point_chunk names the problem if there is one
        }
        if (it.where.filter_mask != 0) it.where = {};
      }
      if (it.where.size == 0) it.bytes = r.read_point_chunk(k);
      batch->push_back(std::move(it));
      if (batch->size() == kCopyBatch) submit();
    }
    submit();
  }

  void flush() {
    if (frames_in_batch_ == 0) return;
    const uint64_t index = chunk_index_++, rows = frames_in_batch_;
    workers_.submit([&pc = pc_, b = std::move(batch_), index, rows, P = P_] {
      std::vector<float> chunk_data(rows * P * 3);
      thread_local std::vector<float> frame;
      size_t stored_i = 0;
      for (uint64_t f = 0; f < rows; ++f) {
        const float* src;
        if (b->is_stored[f]) {
          frame.resize(static_cast<size_t>(kStoredPoints) * 3);
          dataset::decode_point_chunk(b->stored[stored_i++], frame);
          src = frame.data();
        } else {
          src = &b->decoded[b->offset[f]];
        }
        std::copy_n(src, static_cast<size_t>(P) * 3, &chunk_data[f * P * 3]);
      }
      pc.write_chunk(index, chunk_data.data(), rows);
    });
    batch_ = std::make_shared<Batch>();
    frames_in_batch_ = 0;
  }

  const int P_;
  bool groups_;  // the zarr groups, made before the arrays in them
  const bool copy_;
  const int clevel_;
  ZarrArrayWriter pc_, state_, action_, ends_;
  std::optional<ZarrArrayWriter> img_;
  std::optional<dataset::PointChunkLocator> locator_;  // of the episode being copied
  std::filesystem::path locator_path_;
  std::string locator_problem_;  // why a locator could not be made (the first time)
  Workers workers_;              // after the arrays: joined before they go
  std::shared_ptr<Batch> batch_;
  uint64_t chunk_index_ = 0, frames_in_batch_ = 0;
  int64_t end_ = 0;
  std::vector<float> xyz_;
};

}  // namespace

std::unique_ptr<ExportSink> make_dp3_zarr_sink(const std::filesystem::path& root,
                                               const ExportLayout& layout,
                                               const ExportOptions& options, int jobs) {
  return std::make_unique<Dp3ZarrSink>(root, layout, options, jobs);
}

}  // namespace omnidp::converters::detail
