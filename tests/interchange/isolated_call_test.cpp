// run_isolated (interchange/src/isolated_call.hpp): a parser's crash, hang, exception or silent exit in the
// child process comes back as an Error naming the file; a value comes back whole.
#include <doctest/doctest.h>

#include <signal.h>
#include <unistd.h>

#include <new>
#include <vector>
#include <string>

#include "isolated_call.hpp"

using namespace bvhtok;
using isolated_internal::ChildLimits;
using isolated_internal::run_isolated;

TEST_CASE("run_isolated: values and errors come back; crashes, hangs, exceptions and silent exits become errors") {
  const Expected<std::string> value = run_isolated([] { return Expected<std::string>(std::string(100000, 'x') + "end"); }, "f.fbx", "assimp");
  REQUIRE(value.ok());
  CHECK(value->size() == 100003);
  CHECK(value->substr(100000) == "end");
  const Expected<std::string> error = run_isolated([] { return Expected<std::string>(file_error("f.fbx", "not a character")); }, "f.fbx", "assimp");
  REQUIRE_FALSE(error.ok());
  CHECK(error.error().file == "f.fbx");
  CHECK(error.error().message == "not a character");
  const Expected<std::string> crash = run_isolated([]() -> Expected<std::string> { ::raise(SIGSEGV); return std::string(); }, "f.fbx", "assimp");
  REQUIRE_FALSE(crash.ok());
  CHECK(crash.error().file == "f.fbx");
  CHECK_MESSAGE(crash.error().message.find("assimp crashed reading it (signal 11") == 0, crash.error().message);
  ChildLimits one_second;
  one_second.seconds = 1;
  const Expected<std::string> hang = run_isolated([]() -> Expected<std::string> { ::sleep(30); return std::string(); }, "f.fbx", "assimp", one_second);
  REQUIRE_FALSE(hang.ok());
  CHECK(hang.error().message == "assimp did not finish reading it within 1 s");
  ChildLimits small;
  small.address_space_bytes = 200ull << 20;
  const Expected<std::string> greedy = run_isolated(
      []() -> Expected<std::string> {
        std::vector<std::vector<char>> blocks;
        for (int i = 0; i < 1000; ++i) blocks.emplace_back(std::size_t{16} << 20, 'x');  // 16 GB, touched
        return std::string(1, blocks.back()[0]);
      },
      "f.fbx", "assimp", small);
  REQUIRE_FALSE(greedy.ok());
  CHECK_MESSAGE((greedy.error().message.find("assimp needed more than 200 MiB") == 0 || greedy.error().message == "std::bad_alloc"),
                greedy.error().message);
  const Expected<std::string> thrown = run_isolated([]() -> Expected<std::string> { throw std::bad_alloc(); }, "f.fbx", "assimp");
  REQUIRE_FALSE(thrown.ok());
  CHECK(thrown.error().message == "std::bad_alloc");
  const Expected<std::string> silent = run_isolated([]() -> Expected<std::string> { ::_exit(3); }, "f.fbx", "assimp");
  REQUIRE_FALSE(silent.ok());
  CHECK(silent.error().message.find("without a result") != std::string::npos);
}
