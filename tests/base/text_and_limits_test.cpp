// The UTF-8 rule (data-spec/text.md), json_text, and the documented limits (data-spec/limits.md).
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <string>

#include "bvhtok/base/base64.hpp"
#include "bvhtok/base/json_text.hpp"
#include "bvhtok/base/limits.hpp"
#include "bvhtok/base/utf8.hpp"
#include "bvhtok/base/yaml_config.hpp"

using namespace bvhtok;

TEST_CASE("UTF-8 is recognised exactly") {
  CHECK(is_utf8("plain ascii"));
  CHECK(is_utf8("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80"));
  CHECK_FALSE(is_utf8("caf\xe9"));              // Latin-1
  CHECK_FALSE(is_utf8("\xc0\xaf"));             // overlong '/'
  CHECK_FALSE(is_utf8("\xed\xa0\x80"));         // a surrogate
  CHECK_FALSE(is_utf8("\xf4\x90\x80\x80"));     // past U+10FFFF
  CHECK_FALSE(is_utf8("\xe2\x82"));             // cut short
}

TEST_CASE("stray bytes are read as Latin-1; valid UTF-8 is kept; the conversion is idempotent") {
  CHECK(utf8_from_mixed("caf\xe9") == "caf\xc3\xa9");
  CHECK(utf8_from_mixed("caf\xc3\xa9") == "caf\xc3\xa9");
  CHECK(utf8_from_mixed("\xff\xfe") == "\xc3\xbf\xc3\xbe");
  const std::string mixed = "na\xefve caf\xc3\xa9 \xe2\x82";
  const std::string once = utf8_from_mixed(mixed);
  CHECK(is_utf8(once));
  CHECK(utf8_from_mixed(once) == once);
}

TEST_CASE("json_text writes bad UTF-8 as U+FFFD instead of throwing") {
  const nlohmann::json value = {{"file", std::string("caf\xe9.bvh")}};
  std::string text;
  REQUIRE_NOTHROW(text = json_text(value));
  CHECK(text == "{\"file\":\"caf\xef\xbf\xbd.bvh\"}");
  CHECK(nlohmann::json::parse(text)["file"] == "caf\xef\xbf\xbd.bvh");
}

TEST_CASE("limits refuse counts above them and non-finite counts, naming the file and the limit") {
  CHECK(check_count(100, kMaxClipFrames, "frames", "a.bvh"));
  const Status big = check_count(1e12, kMaxClipFrames, "frames", "a.bvh");
  REQUIRE_FALSE(big);
  CHECK(big.error().file == "a.bvh");
  CHECK(big.error().message.find(std::to_string(kMaxClipFrames)) != std::string::npos);
  CHECK_FALSE(check_count(std::numeric_limits<double>::quiet_NaN(), kMaxClipFrames, "frames", "a.bvh"));
  CHECK_FALSE(check_count(std::numeric_limits<double>::infinity(), kMaxClipFrames, "frames", "a.bvh"));
  CHECK(check_frame_rate(20, "--fps"));
  for (double bad : {0.0, -5.0, 1e7, 1e-300, std::nan("")}) CHECK_FALSE(check_frame_rate(bad, "--fps"));
}

TEST_CASE("a YAML config refuses .inf and .nan for floating-point keys, naming the key and its position") {
  double rate = 1e-3;
  int steps = 0;
  const std::map<std::string, std::map<std::string, config::FieldReader>> sections = {
      {"training", {{"learning_rate", config::into(rate)}, {"steps", config::into(steps)}}}};
  CHECK(config::read_sections("codec config", "training:\n  learning_rate: 0.5\n", sections));
  CHECK(rate == 0.5);
  for (const char* bad : {".inf", "-.inf", ".nan"}) {
    CAPTURE(bad);
    const Status s = config::read_sections("codec config", std::string("training:\n  learning_rate: ") + bad + "\n", sections);
    REQUIRE_FALSE(s);
    CHECK(s.error().line == 2);
    CHECK(s.error().message.find("training.learning_rate") != std::string::npos);
    CHECK(s.error().message.find("finite") != std::string::npos);
  }
}

TEST_CASE("utf8_from_utf16: both byte orders, surrogate pairs, unpaired surrogates and an odd last byte") {
  // "é€😀" = U+00E9 U+20AC U+1F600 (a surrogate pair D83D DE00)
  const std::string be("\x00\xe9\x20\xac\xd8\x3d\xde\x00", 8), le("\xe9\x00\xac\x20\x3d\xd8\x00\xde", 8);
  const std::string expected = "\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80";
  CHECK(utf8_from_utf16(be, true) == expected);
  CHECK(utf8_from_utf16(le, false) == expected);
  CHECK(utf8_from_utf16(std::string("\x00\x41\xd8\x3d\x00\x42", 6), true) == "A\xef\xbf\xbd" "B");  // high alone
  CHECK(utf8_from_utf16(std::string("\xde\x00\x00\x41", 4), true) == "\xef\xbf\xbd" "A");           // low alone
  CHECK(utf8_from_utf16(std::string("\x00\x41\x00", 3), true) == "A\xef\xbf\xbd");                 // odd byte
  CHECK(utf8_from_utf16(std::string("\xd8\x3d", 2), true) == "\xef\xbf\xbd");                      // pair cut off
  CHECK(is_utf8(utf8_from_utf16(std::string("\xdb\xff\xdf\xff", 4), true)));                       // U+10FFFF
}

TEST_CASE("base64_encode: RFC 4648's test vectors, and every byte value") {
  CHECK(base64_encode("") == "");
  CHECK(base64_encode("f") == "Zg==");
  CHECK(base64_encode("fo") == "Zm8=");
  CHECK(base64_encode("foo") == "Zm9v");
  CHECK(base64_encode("foob") == "Zm9vYg==");
  CHECK(base64_encode("fooba") == "Zm9vYmE=");
  CHECK(base64_encode("foobar") == "Zm9vYmFy");
  std::string all;
  for (int b = 0; b < 256; ++b) all += static_cast<char>(b);
  const std::string encoded = base64_encode(all);
  CHECK(encoded.size() == 344);
  CHECK(encoded.substr(0, 8) == "AAECAwQF");
  CHECK(encoded.substr(encoded.size() - 8) == "/P3+/w==");  // python3 -c "import base64; print(base64.b64encode(bytes(range(256))))"
}
