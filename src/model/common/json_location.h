#pragma once
// Where a value sits in a JSON text, by its JSON pointer (RFC 6901: "/logs/2/feeds"), so an
// error about a value found in the parsed document can name its line and column. The text
// is one that ParseJsonText accepted (valid, nested at most kMaxJsonDepth deep).

#include <string>
#include <utility>

namespace mvemcal {

// The JSON pointer of a member key or an array index under `parent` ("" is the root).
std::string JsonPointerChild(const std::string& parent, const std::string& key);
std::string JsonPointerChild(const std::string& parent, size_t index);

// The decoded text (UTF-8) of the JSON string whose opening quote is text[*at]; *at moves
// past its closing quote. Escapes as RFC 8259: \" \\ \/ \b \f \n \r \t, \uXXXX and surrogate
// pairs.
std::string DecodeJsonString(const std::string& text, size_t* at);

// (line, column) from 1 of a byte of a text (a UTF-8 byte order mark is not counted).
std::pair<int, int> LineColumnOfByte(const std::string& text, size_t byte);

// (line, column) from 1 of the member's key (for an object member) or of the value (for an
// array element or the root); (0, 0) if the text has no such value.
std::pair<int, int> JsonLocation(const std::string& text, const std::string& pointer);

}  // namespace mvemcal
