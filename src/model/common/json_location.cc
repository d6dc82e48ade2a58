#include "model/common/json_location.h"

#include <cstdint>
#include <string_view>

namespace mvemcal {
namespace {

// Appends code point cp to out as UTF-8 (the encoding nlohmann keeps keys in).
void AppendUtf8(uint32_t cp, std::string* out) {
  if (cp < 0x80) {
    out->push_back(static_cast<char>(cp));
  } else if (cp < 0x800) {
    out->push_back(static_cast<char>(0xC0 | (cp >> 6)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else if (cp < 0x10000) {
    out->push_back(static_cast<char>(0xE0 | (cp >> 12)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else {
    out->push_back(static_cast<char>(0xF0 | (cp >> 18)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  }
}

uint32_t Hex4(const std::string& s, size_t* i) {
  uint32_t v = 0;
  for (int k = 0; k < 4 && *i < s.size(); ++k, ++*i) {
    const char c = s[*i];
    v = v * 16 + static_cast<uint32_t>(c <= '9' ? c - '0' : (c | 0x20) - 'a' + 10);
  }
  return v;
}

// A scan of the text that follows pointers down to the target, without building values.
// Recursion is bounded by the nesting, which ParseJsonText has limited.
class Scanner {
 public:
  Scanner(const std::string& text, const std::string& target) : s_(text), target_(target) {}

  size_t Find() {
    if (s_.compare(0, 3, "\xEF\xBB\xBF") == 0) i_ = 3;  // a UTF-8 byte order mark
    Value("");
    return found_;
  }

 private:
  bool Done() const { return found_ != std::string::npos || i_ >= s_.size(); }
  void Space() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r'))
      ++i_;
  }
  // At the opening quote; returns the decoded string and stands after the closing one.
  std::string String() { return DecodeJsonString(s_, &i_); }
  void Value(const std::string& path) {
    Space();
    if (Done()) return;
    if (path == target_) {
      found_ = i_;
      return;
    }
    // Only a prefix of the target is worth entering.
    const bool on_the_way = target_.compare(0, path.size(), path) == 0 &&
                            (target_.size() == path.size() || target_[path.size()] == '/');
    const char c = s_[i_];
    if (c == '{' || c == '[') {
      ++i_;
      for (size_t index = 0;; ++index) {
        Space();
        if (Done()) return;
        if (s_[i_] == '}' || s_[i_] == ']') {
          ++i_;
          return;
        }
        std::string child;
        if (c == '{') {
          const size_t key_at = i_;
          child = JsonPointerChild(path, String());
          if (child == target_) {
            found_ = key_at;
            return;
          }
          Space();
          ++i_;  // the colon
        } else {
          child = JsonPointerChild(path, index);
        }
        if (on_the_way) {
          Value(child);
        } else {
          Skip();
        }
        Space();
        if (i_ < s_.size() && s_[i_] == ',') ++i_;
      }
    }
    Skip();
  }
  // Past one value, not looking inside it.
  void Skip() {
    Space();
    if (i_ >= s_.size()) return;
    const char c = s_[i_];
    if (c == '"') {
      String();
      return;
    }
    if (c == '{' || c == '[') {
      int level = 0;
      while (i_ < s_.size()) {
        const char d = s_[i_];
        if (d == '"') {
          String();
          continue;
        }
        ++i_;
        if (d == '{' || d == '[') {
          ++level;
        } else if ((d == '}' || d == ']') && --level == 0) {
          return;
        }
      }
      return;
    }
    // A number, true, false or null: up to the next delimiter.
    while (i_ < s_.size() && std::string_view(",]} \t\n\r").find(s_[i_]) == std::string_view::npos)
      ++i_;
  }

  const std::string& s_;
  const std::string& target_;
  size_t i_ = 0;
  size_t found_ = std::string::npos;
};

}  // namespace

std::string DecodeJsonString(const std::string& s, size_t* at) {
  size_t& i = *at;
  std::string out;
  ++i;
  while (i < s.size() && s[i] != '"') {
    if (s[i] != '\\') {
      out.push_back(s[i++]);
      continue;
    }
    if (++i >= s.size()) break;
    const char e = s[i++];
    switch (e) {
      case 'b': out.push_back('\b'); break;
      case 'f': out.push_back('\f'); break;
      case 'n': out.push_back('\n'); break;
      case 'r': out.push_back('\r'); break;
      case 't': out.push_back('\t'); break;
      case 'u': {
        uint32_t cp = Hex4(s, &i);
        if (cp >= 0xD800 && cp < 0xDC00 && i + 1 < s.size() && s[i] == '\\') {
          i += 2;
          cp = 0x10000 + ((cp - 0xD800) << 10) + (Hex4(s, &i) - 0xDC00);
        }
        AppendUtf8(cp, &out);
        break;
      }
      default: out.push_back(e);  // " \ /
    }
  }
  ++i;
  return out;
}

std::string JsonPointerChild(const std::string& parent, const std::string& key) {
  std::string out = parent + "/";
  for (char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out.push_back(c);
    }
  }
  return out;
}

std::string JsonPointerChild(const std::string& parent, size_t index) {
  return parent + "/" + std::to_string(index);
}

std::pair<int, int> LineColumnOfByte(const std::string& text, size_t byte) {
  int line = 1, column = 1;
  for (size_t i = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0; i < byte && i < text.size();
       ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return {line, column};
}

std::pair<int, int> JsonLocation(const std::string& text, const std::string& pointer) {
  const size_t at = Scanner(text, pointer).Find();
  if (at == std::string::npos) return {0, 0};
  return LineColumnOfByte(text, at);
}

}  // namespace mvemcal
