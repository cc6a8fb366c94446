// Thread ranks: data-parallel training on the threads of one process (torch_support::run_on_thread_ranks,
// used by the codec when it has two or more compute threads). Their collectives sum and broadcast
// exactly, in rank order, whatever the tensor's layout; a rank that fails stops the others at their
// next collective with its error, never a hang; and a codec trained on 2 thread ranks is
// reproducible with its seed, resumes bit-identically, and nearly gives the weights of one thread.
#include <torch/torch.h>
#undef CHECK

#include <chrono>
#include <mutex>
#include <thread>
#include <atomic>

#include "bvhtok/torch_support/collective.hpp"
#include "codec_test_support.hpp"
#include "vqvae.hpp"  // codec/src

using namespace bvhtok;
using bvhtok::torch_support::Collective;
using bvhtok::torch_support::run_on_thread_ranks;

namespace {

// Rank r's tensors: values that differ per rank, in three layouts and four types.
std::vector<torch::Tensor> rank_tensors(int r) {
  torch::manual_seed(static_cast<std::uint64_t>(100 + r));  // each thread's own generator use, one at a time below
  return {torch::randn({1000}),                                                           // float32, contiguous
          torch::randn({4, 6, 1, 5}).contiguous(at::MemoryFormat::ChannelsLast),          // dense, not contiguous
          torch::randn({8, 6}).t(),                                                       // a transposed view
          torch::randn({7}, torch::kDouble),
          torch::arange(5, torch::kLong) * (r + 1),
          torch::arange(3, torch::kInt) + r};
}

}  // namespace

TEST_CASE("thread ranks sum and broadcast exactly, in rank order, in any layout") {
  constexpr int kRanks = 3;
  std::mutex generator;  // torch's default generator, shared by the threads
  std::vector<std::vector<torch::Tensor>> inputs(kRanks), sums(kRanks), broadcasts(kRanks);
  const Status s = run_on_thread_ranks(kRanks, [&](Collective& ranks) -> Status {
    CHECK(ranks.shares_data());
    CHECK(ranks.world_size() == kRanks);
    const int r = ranks.rank();
    std::vector<torch::Tensor> mine;
    {
      std::lock_guard<std::mutex> lock(generator);
      mine = rank_tensors(r);
    }
    for (const torch::Tensor& t : mine) inputs[static_cast<std::size_t>(r)].push_back(t.clone());
    ranks.sum(mine);
    sums[static_cast<std::size_t>(r)] = mine;
    std::vector<torch::Tensor> theirs = {torch::full({4}, static_cast<float>(r)), torch::full({2, 3}, static_cast<double>(r), torch::kDouble).t()};
    ranks.broadcast(theirs);
    broadcasts[static_cast<std::size_t>(r)] = theirs;
    torch::Tensor one = torch::full({3}, static_cast<float>(r + 1));
    ranks.sum(one);
    CHECK(one.equal(torch::full({3}, 6.f)));
    return {};
  });
  REQUIRE_MESSAGE(s.ok(), (s.ok() ? "" : s.error().to_string()));
  for (std::size_t i = 0; i < inputs[0].size(); ++i) {
    CAPTURE(i);
    torch::Tensor expected = inputs[0][i].clone();
    for (int r = 1; r < kRanks; ++r) expected += inputs[static_cast<std::size_t>(r)][i];  // rank order: the same rounding
    for (int r = 0; r < kRanks; ++r) {
      CHECK(sums[static_cast<std::size_t>(r)][i].equal(expected));
      CHECK(sums[static_cast<std::size_t>(r)][i].strides() == inputs[0][i].strides());  // in place, the layout kept
    }
  }
  for (int r = 0; r < kRanks; ++r) {
    CHECK(broadcasts[static_cast<std::size_t>(r)][0].equal(torch::zeros({4})));
    CHECK(broadcasts[static_cast<std::size_t>(r)][1].equal(torch::zeros({3, 2}, torch::kDouble)));
  }
}

TEST_CASE("a thread rank that fails stops the others at their next collective with its error") {
  for (bool throws : {false, true}) {
    CAPTURE(throws);
    const auto start = std::chrono::steady_clock::now();
    int others_stopped = 0;
    std::mutex count;
    const Status s = run_on_thread_ranks(3, [&](Collective& ranks) -> Status {
      if (ranks.rank() == 1) {
        if (throws) throw std::runtime_error("rank 1 threw");
        return general_error("rank 1 failed");
      }
      torch::Tensor t = torch::ones({10});
      try {
        for (int i = 0; i < 1000000; ++i) ranks.sum(t);  // would wait for rank 1 for ever
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(count);
        ++others_stopped;
        return general_error(e.what());
      }
      return {};
    });
    REQUIRE(!s.ok());
    CHECK(s.error().message == (throws ? "rank 1 threw" : "rank 1 failed"));  // the first failure, not the others'
    CHECK(others_stopped == 2);
    CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < 10);
  }
  // One rank is the calling thread alone.
  int calls = 0;
  CHECK(run_on_thread_ranks(1, [&](Collective& ranks) -> Status {
          ++calls;
          CHECK(!ranks.distributed());
          return {};
        }).ok());
  CHECK(calls == 1);
}

TEST_CASE("thread ranks meet: each rank's work sees every rank's slot, and a failing work leaves only after the others'") {
  constexpr int kRanks = 3;
  std::vector<std::vector<int>> seen(kRanks);
  CHECK(run_on_thread_ranks(kRanks, [&](Collective& ranks) -> Status {
          const int mine = 10 * ranks.rank();
          ranks.meet_threads(&mine, [&](const std::vector<const void*>& all) {
            for (const void* slot : all) seen[static_cast<std::size_t>(ranks.rank())].push_back(*static_cast<const int*>(slot));
          });
          return {};
        }).ok());
  for (const std::vector<int>& values : seen) CHECK(values == std::vector<int>{0, 10, 20});
  // Rank 1's work throws at once; rank 0's reads rank 1's slot (on rank 1's stack) a while later. Rank 1 must
  // not leave (and free it) before then.
  std::atomic<bool> rank1_left{false}, read_while_there{false};
  const Status s = run_on_thread_ranks(2, [&](Collective& ranks) -> Status {
    const std::vector<int> mine(100, ranks.rank() + 1);
    try {
      ranks.meet_threads(&mine, [&](const std::vector<const void*>& all) {
        if (ranks.rank() == 1) throw std::runtime_error("rank 1's work failed");
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        read_while_there = !rank1_left && static_cast<const std::vector<int>*>(all[1])->at(99) == 2;
      });
    } catch (const std::exception& e) {
      rank1_left = true;
      return general_error(e.what());
    }
    return {};
  });
  REQUIRE(!s.ok());
  CHECK(s.error().message == "rank 1's work failed");
  CHECK(read_while_there);
  // Only thread ranks meet.
  Collective alone(DistributedOptions{});
  const int mine = 0;
  CHECK_THROWS_AS(alone.meet_threads(&mine, [](const std::vector<const void*>&) {}), std::logic_error);
}

namespace {

// The largest difference between the parameters and buffers of two codecs' saved states (of
// `quantizer`), and the largest magnitude in the first.
std::pair<double, double> state_difference(const Codec& a, const Codec& b, const std::string& quantizer, const DatasetWindows& w) {
  const auto load = [&](const Codec& codec) {
    Expected<codec::CodecConfig> config = codec::parse_codec_config(codec.config_yaml(), quantizer, w.frames, w.features);
    REQUIRE(config.ok());
    codec::VqVae net(*config, w.features);
    std::istringstream state(test::saved(codec));
    torch::serialize::InputArchive archive;
    archive.load_from(state);
    net->load(archive);
    std::map<std::string, torch::Tensor> out;
    for (const auto& p : net->named_parameters()) out[p.key()] = p.value().detach().clone();
    for (const auto& p : net->named_buffers()) out[p.key()] = p.value().clone();
    return out;
  };
  const auto x = load(a), y = load(b);
  REQUIRE(x.size() == y.size());
  REQUIRE(x.size() > 5);
  double largest = 0, scale = 0;
  for (const auto& [name, tensor] : x) {
    REQUIRE(y.count(name) == 1);
    largest = std::max(largest, (tensor - y.at(name)).abs().max().item<double>());
    scale = std::max(scale, tensor.abs().max().item<double>());
  }
  return {largest, scale};
}

TrainOptions on_threads(long count, unsigned seed, unsigned threads) {
  TrainOptions options = test::steps(count, seed);
  options.threads = threads;
  return options;
}

}  // namespace

TEST_CASE("codec training on 2 thread ranks: reproducible, resumable bit for bit, near one thread's weights") {
  const DatasetWindows& w = test::trinity_windows();
  for (const std::string name : {"vqvae", "rvq"}) {
    CAPTURE(name);
    std::unique_ptr<Codec> a = test::make(name, test::kTinyConfig, w), b = test::make(name, test::kTinyConfig, w);
    double communication = 0;
    REQUIRE(a->train(test::training_data(w), on_threads(20, 5, 2), [&](const CodecTrainProgress& p) {
                 communication = p.communication_seconds;
               }).ok());
    CHECK(communication > 0);  // the ranks exchanged gradients: this ran on thread ranks
    REQUIRE(b->train(test::training_data(w), on_threads(20, 5, 2), {}).ok());
    CHECK(test::saved(*a) == test::saved(*b));

    // One thread, the same whole batches.
    std::unique_ptr<Codec> one = test::make(name, test::kTinyConfig, w);
    communication = -1;
    REQUIRE(one->train(test::training_data(w), test::steps(20, 5), [&](const CodecTrainProgress& p) {
                   communication = p.communication_seconds;
                 }).ok());
    CHECK(communication == 0);
    // For vqvae: the weights differ by rounding only. (rvq's residual layers see residuals so small
    // that rounding moves some nearest codes, and then a dead-code reset, within 20 steps.)
    const auto [largest, scale] = state_difference(*a, *one, name == "rvq" ? "rvq" : "vq", w);
    CAPTURE(largest);
    CHECK(scale > 0.1);
    CHECK(largest > 0);  // the batch was split: sums in another order
    if (name == "vqvae") CHECK(largest < 1e-3 * scale);

    // Stopped at a checkpoint after 10 steps and resumed on 2 thread ranks: the uninterrupted run.
    std::unique_ptr<Codec> first = test::make(name, test::kTinyConfig, w);
    std::string state, training;
    TrainOptions options = on_threads(20, 5, 2);
    options.checkpoint_every = 10;
    options.checkpoint = [&](long step) -> Status {
      CHECK(step == 10);
      state = test::saved(*first);
      std::ostringstream out;
      if (Status s = first->save_training_state(out); !s) return s;
      training = out.str();
      return general_error("stop here");
    };
    const Status stopped = first->train(test::training_data(w), options, {});
    REQUIRE(!stopped.ok());
    CHECK(stopped.error().message.find("stop here") != std::string::npos);
    std::unique_ptr<Codec> resumed = test::make(name, test::kTinyConfig, w);
    std::istringstream state_in(state), training_in(training);
    REQUIRE(resumed->load(state_in).ok());
    REQUIRE(resumed->load_training_state(training_in).ok());
    REQUIRE(resumed->train(test::training_data(w), on_threads(20, 99, 2), {}).ok());
    CHECK(resumed->trained_steps() == 20);
    CHECK(test::saved(*resumed) == test::saved(*a));
  }
}

TEST_CASE("a stop check that fails stops codec training after that step, on one thread and on 2 thread ranks") {
  const DatasetWindows& w = test::trinity_windows();
  for (unsigned threads : {1u, 2u}) {
    CAPTURE(threads);
    std::unique_ptr<Codec> codec = test::make("vqvae", test::kTinyConfig, w);
    TrainOptions options = on_threads(1000, 5, threads);
    int checks = 0;
    options.stop_check = [&]() -> Status {
      ++checks;  // rank 0 alone asks
      return checks < 3 ? Status{} : general_error("asked to stop");
    };
    long reported = 0;
    const Status stopped = codec->train(test::training_data(w), options, [&](const CodecTrainProgress& p) { reported = p.step; });
    REQUIRE_FALSE(stopped.ok());
    CHECK(stopped.error().message.find("asked to stop") != std::string::npos);
    CHECK(checks == 3);
    CHECK(reported == 3);
    CHECK(codec->trained_steps() == 3);
  }
}
