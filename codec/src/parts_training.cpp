// PartsCodec::train: the parts one after another, or together on threads of their own, with one
// progress report and checkpoints that hold every part at a step boundary.
#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <numeric>
#include <thread>

#include "parts_codec.hpp"

namespace bvhtok::codec {

namespace {

// Joins the parts' reports into the progress of the whole codec: every stream's latest usage, the
// step counted over all parts.
class PartsProgress {
 public:
  PartsProgress(std::size_t streams, std::vector<std::size_t> first_streams, long total_steps,
                const std::function<void(const CodecTrainProgress&)>& report)
      : usage_(streams), first_streams_(std::move(first_streams)), total_steps_(total_steps), report_(report) {}

  /// Part `k` (with `streams` streams) reports `p`; `step` is the whole codec's step.
  void add(std::size_t k, std::size_t streams, const CodecTrainProgress& p, long step) {
    const auto first = usage_.begin() + static_cast<std::ptrdiff_t>(first_streams_[k]);
    if (p.streams.size() == streams) std::copy(p.streams.begin(), p.streams.end(), first);
    else *first = {p.perplexity, p.codes_used};
    if (!report_) return;
    CodecTrainProgress outer = p;
    outer.step = step;
    outer.steps = total_steps_;
    outer.streams = usage_;
    report_(outer);
  }

 private:
  std::vector<StreamUsage> usage_;
  std::vector<std::size_t> first_streams_;
  long total_steps_;
  const std::function<void(const CodecTrainProgress&)>& report_;
};

// The parts' threads meet here for checkpoints: a checkpoint is taken when every part still training
// waits at one; a part that ends leaves (and may complete a meeting). After an error every part
// stops at its next step (through TrainOptions::stop_check), or at its next checkpoint.
class CheckpointMeeting {
 public:
  CheckpointMeeting(std::size_t parts, std::function<Status(long)> save) : steps_(parts, 0), running_(parts), save_(std::move(save)) {}

  /// Part `k` has done `step` steps and waits for the others; the checkpoint's error, or an earlier
  /// part's failure, comes back to stop it.
  Status arrive(std::size_t k, long step) {
    std::unique_lock<std::mutex> lock(mutex_);
    steps_[k] = step;
    if (!failure_.ok()) return failure_;
    const long meeting = meetings_;
    if (++waiting_ == running_) hold_meeting();
    else changed_.wait(lock, [&] { return meetings_ != meeting || !failure_.ok(); });
    return failure_;
  }
  /// Part `k` has finished (`result`: how), at `step` steps.
  void leave(std::size_t k, long step, const Status& result) {
    std::lock_guard<std::mutex> lock(mutex_);
    steps_[k] = step;
    --running_;
    if (!result.ok() && failure_.ok()) failure_ = result;
    if (waiting_ > 0 && waiting_ == running_ && failure_.ok()) hold_meeting();
    changed_.notify_all();
  }
  /// Steps done by all parts together when they last reported.
  long steps() const { return std::accumulate(steps_.begin(), steps_.end(), 0L); }
  /// The first failure of a part or a checkpoint so far (OK while there is none).
  Status failure() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return failure_;
  }

 private:
  void hold_meeting() {  // with the lock held, every running part waiting
    if (Status s = save_(steps()); !s) failure_ = s;
    waiting_ = 0;
    ++meetings_;
    changed_.notify_all();
  }

  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<long> steps_;
  std::size_t running_, waiting_ = 0;
  long meetings_ = 0;
  Status failure_;
  std::function<Status(long)> save_;
};

}  // namespace

std::vector<std::size_t> PartsCodec::first_streams() const {
  std::vector<std::size_t> out;
  for (std::size_t k = 0, first = 0; k < parts_.size(); first += parts_[k].codec->streams().size(), ++k) out.push_back(first);
  return out;
}

Status PartsCodec::train(const CodecTrainingData& data, const TrainOptions& options,
                         const std::function<void(const CodecTrainProgress&)>& progress) {
  if (Status s = check_windows(data.train, frames_, features_, "training windows"); !s) return s;
  const bool validate = data.validation.shape.size() == 3 && data.validation.shape[0] > 0;
  if (validate)
    if (Status s = check_windows(data.validation, frames_, features_, "validation windows"); !s) return s;
  const bool together = config_.training == "together";
  if (together && options.distributed.distributed())
    return general_error("the parts codec trains its parts together on one process only: set training: sequential in its config "
                         "for a data-parallel run");
  // Each part's columns of the windows; they live until training ends.
  std::vector<std::vector<float>> train(parts_.size()), validation(parts_.size());
  std::vector<CodecTrainingData> part_data;
  for (std::size_t k = 0; k < parts_.size(); ++k) {
    const int width = static_cast<int>(parts_[k].columns.size());
    train[k] = part_windows(data.train, k);
    if (validate) validation[k] = part_windows(data.validation, k);
    part_data.push_back({view_of(train[k], data.train.shape[0], frames_, width),
                         view_of(validation[k], validate ? data.validation.shape[0] : 0, frames_, width), data.train_total,
                         data.validation_total});
  }
  if (together) return train_together(part_data, options, progress);
  PartsProgress report(streams_.size(), first_streams(), static_cast<long>(parts_.size()) * options.steps, progress);
  for (std::size_t k = 0; k < parts_.size(); ++k) {
    const long offset = static_cast<long>(k) * options.steps;
    TrainOptions part_options = options;
    if (options.checkpoint) part_options.checkpoint = [&options, offset](long step) { return options.checkpoint(offset + step); };
    const std::size_t streams = parts_[k].codec->streams().size();
    parts_[k].started = true;
    const Status trained = parts_[k].codec->train(part_data[k], part_options, [&](const CodecTrainProgress& p) {
      report.add(k, streams, p, offset + p.step);
    });
    if (!trained) return general_error("part '" + parts_[k].group.name + "': " + trained.error().message);
  }
  return {};
}

Status PartsCodec::train_together(const std::vector<CodecTrainingData>& data, const TrainOptions& options,
                                  const std::function<void(const CodecTrainProgress&)>& progress) {
  const std::size_t n = parts_.size();
  PartsProgress report(streams_.size(), first_streams(), static_cast<long>(n) * options.steps, progress);
  CheckpointMeeting meeting(n, options.checkpoint ? options.checkpoint : std::function<Status(long)>([](long) { return Status{}; }));
  std::mutex mutex;  // guards the report and the start
  std::condition_variable started_changed;
  std::vector<bool> started(n, false);
  std::vector<long> steps(n);
  for (std::size_t k = 0; k < n; ++k) steps[k] = parts_[k].codec->trained_steps();
  std::vector<Status> results(n);
  std::vector<char> stopped_by_others(n, 0);  // each written by its own part's thread only
  const auto mark_started = [&](std::size_t k) {  // with `mutex` held
    if (!started[k]) {
      started[k] = true;
      started_changed.notify_all();
    }
  };
  std::vector<std::thread> threads;
  for (std::size_t k = 0; k < n; ++k) {
    parts_[k].started = true;
    threads.emplace_back([&, k] {
      TrainOptions part_options = options;
      part_options.threads = std::max(1u, options.threads / static_cast<unsigned>(n));
      part_options.stop_check = [&, k]() -> Status {
        if (options.stop_check)
          if (Status s = options.stop_check(); !s) return s;
        if (meeting.failure().ok()) return {};
        stopped_by_others[k] = true;
        return general_error("stopped: another part failed");
      };
      part_options.checkpoint = nullptr;
      if (options.checkpoint)
        part_options.checkpoint = [&, k](long step) {
          {
            std::lock_guard<std::mutex> lock(mutex);
            mark_started(k);  // a codec may reach a checkpoint before it reports progress: the next part must start
          }
          return meeting.arrive(k, step);
        };
      const std::size_t streams = parts_[k].codec->streams().size();
      const Status trained = parts_[k].codec->train(data[k], part_options, [&](const CodecTrainProgress& p) {
        std::lock_guard<std::mutex> lock(mutex);
        steps[k] = p.step;
        report.add(k, streams, p, std::accumulate(steps.begin(), steps.end(), 0L));
        mark_started(k);
      });
      results[k] = trained.ok() ? Status{} : general_error("part '" + parts_[k].group.name + "': " + trained.error().message);
      meeting.leave(k, parts_[k].codec->trained_steps(), results[k]);
      std::lock_guard<std::mutex> lock(mutex);
      mark_started(k);
    });
    // The next part starts once this one has built its network and taken a step: networks are built
    // from torch's global generator, so one at a time keeps a seeded run reproducible.
    std::unique_lock<std::mutex> lock(mutex);
    started_changed.wait(lock, [&] { return started[k]; });
  }
  for (std::thread& t : threads) t.join();
  for (std::size_t k = 0; k < n; ++k)  // the failure itself, not a part it stopped
    if (!results[k] && !stopped_by_others[k]) return results[k];
  for (const Status& s : results)
    if (!s) return s;
  return {};
}

}  // namespace bvhtok::codec
