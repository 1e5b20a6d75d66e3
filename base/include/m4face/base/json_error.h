// Where a JSON text stops parsing and why, as an Error with line:column, for every reader
// of user JSON (face files, muscle sets, viseme tables, ARKit captures and mappings).
// nlohmann's DOM parser throws out_of_range for a number it cannot hold (1e400) and loses
// the position; its SAX parser reports both. A template on the JSON type, so this header
// needs nothing but the standard library until a reader that has nlohmann uses it:
//   auto doc = nlohmann::json::parse(text, nullptr, false);  // no exceptions
//   if (doc.is_discarded()) return json_syntax_error<nlohmann::json>(text, file);
#pragma once

#include <algorithm>
#include <cstddef>
#include <string>
#include <string_view>

#include "m4face/base/result.h"

namespace m4face {

template <class Json>
Error json_syntax_error(std::string_view text, const std::string& file) {
  struct Failure : Json::json_sax_t {
    using typename Json::json_sax_t::binary_t;
    using typename Json::json_sax_t::number_float_t;
    using typename Json::json_sax_t::number_integer_t;
    using typename Json::json_sax_t::number_unsigned_t;
    using typename Json::json_sax_t::string_t;
    size_t byte = 0;
    std::string message = "not valid JSON";
    bool null() override { return true; }
    bool boolean(bool) override { return true; }
    bool number_integer(number_integer_t) override { return true; }
    bool number_unsigned(number_unsigned_t) override { return true; }
    bool number_float(number_float_t, const string_t&) override { return true; }
    bool string(string_t&) override { return true; }
    bool binary(binary_t&) override { return true; }
    bool start_object(std::size_t) override { return true; }
    bool key(string_t&) override { return true; }
    bool end_object() override { return true; }
    bool start_array(std::size_t) override { return true; }
    bool end_array() override { return true; }
    bool parse_error(std::size_t position, const std::string&,
                     const typename Json::exception& ex) override {
      byte = position;
      message = ex.what();
      // "[json.exception.parse_error.101] parse error at line 1, column 2: why" -> "why";
      // "[json.exception.out_of_range.406] number overflow parsing '1e400'" -> the rest.
      if (message.rfind("[json.exception", 0) == 0) {
        const size_t colon = message.find(": ");
        const size_t bracket = message.find("] ");
        if (colon != std::string::npos)
          message = message.substr(colon + 2);
        else if (bracket != std::string::npos)
          message = message.substr(bracket + 2);
      }
      return false;
    }
  } failure;
  Json::sax_parse(text.begin(), text.end(), &failure);
  Location where;
  where.file = file;
  where.line = 1;
  where.column = 1;
  const size_t end = std::min(failure.byte > 0 ? failure.byte - 1 : 0, text.size());
  for (size_t i = 0; i < end; ++i) {
    if (text[i] == '\n') {
      ++where.line;
      where.column = 1;
    } else {
      ++where.column;
    }
  }
  return make_error(ErrorKind::kSyntax, "JSON: " + failure.message, std::move(where));
}

}  // namespace m4face
