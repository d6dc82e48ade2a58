// JsonLocation finds the line and column of a value by its JSON pointer (RFC 6901), for the
// cases the key-name search got wrong: a key that occurs in several entries, escaped keys,
// keys holding '/' or '~', and strings that look like keys.

#include "model/common/json_location.h"

#include <gtest/gtest.h>

#include <string>

namespace mvemcal {
namespace {

TEST(JsonLocation, FindsMembersAndElementsByPointer) {
  const std::string text =
      "{\"logs\": [\n"
      "  {\"file\": \"a.csv\", \"feeds\": [\"x\"]},\n"
      "  {\"file\": \"b.csv\",\n"
      "   \"feeds\": [\"y\", \"z\"]}],\n"
      " \"a/b~c\": {\"k\": \"\\\"feeds\\\": 1\", \"caf\\u00e9\": [true, null, -1.5e3, {}]}}";
  using P = std::pair<int, int>;
  EXPECT_EQ(JsonLocation(text, ""), P(1, 1));
  EXPECT_EQ(JsonLocation(text, "/logs"), P(1, 2));
  EXPECT_EQ(JsonLocation(text, "/logs/0"), P(2, 3));
  EXPECT_EQ(JsonLocation(text, "/logs/1/feeds"), P(4, 4));
  EXPECT_EQ(JsonLocation(text, "/logs/1/feeds/1"), P(4, 19));
  EXPECT_EQ(JsonLocation(text, JsonPointerChild("", "a/b~c")), P(5, 2));
  EXPECT_EQ(JsonPointerChild("", "a/b~c"), "/a~1b~0c");
  EXPECT_EQ(JsonLocation(text, "/a~1b~0c/caf\xc3\xa9"), P(5, 33));
  EXPECT_EQ(JsonLocation(text, "/a~1b~0c/caf\xc3\xa9/3"), P(5, 67));
  EXPECT_EQ(JsonLocation(text, "/logs/2"), P(0, 0));
  EXPECT_EQ(JsonLocation(text, "/nothing"), P(0, 0));
  // A UTF-8 byte order mark (a file saved by Notepad) is skipped, as the parser skips it.
  EXPECT_EQ(JsonLocation("\xEF\xBB\xBF{\"a\": [1, 2]}", "/a/1"), P(1, 11));
}

}  // namespace
}  // namespace mvemcal
