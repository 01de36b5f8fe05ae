// A strict JSON reader and the controller factories for the designs of `flexjoint design
// ... --json` (see design_json.hpp).
#include "flexjoint/design_json.hpp"

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <new>
#include <sstream>
#include <stdexcept>

namespace flexjoint {

// ---- Json -------------------------------------------------------------------------------

Json Json::boolean(bool b) {
  Json j;
  j.type_ = Type::Bool;
  j.b_ = b;
  return j;
}
Json Json::number(double x) {
  Json j;
  j.type_ = Type::Number;
  j.x_ = x;
  return j;
}
Json Json::string(std::string s) {
  Json j;
  j.type_ = Type::String;
  j.s_ = std::move(s);
  return j;
}
Json Json::array(Array a) {
  Json j;
  j.type_ = Type::Array;
  j.a_ = std::move(a);
  return j;
}
Json Json::object(Object o) {
  Json j;
  j.type_ = Type::Object;
  j.o_ = std::move(o);
  return j;
}

const char* Json::type_name(Type t) {
  switch (t) {
    case Type::Null:
      return "null";
    case Type::Bool:
      return "a boolean";
    case Type::Number:
      return "a number";
    case Type::String:
      return "a string";
    case Type::Array:
      return "an array";
    case Type::Object:
      return "an object";
  }
  return "?";
}

namespace {

[[noreturn]] void wrong_type(Json::Type want, Json::Type got) {
  throw std::invalid_argument(std::string("JSON value: expected ") + Json::type_name(want) +
                              ", got " + Json::type_name(got));
}

}  // namespace

bool Json::as_bool() const {
  if (type_ != Type::Bool) wrong_type(Type::Bool, type_);
  return b_;
}
double Json::as_number() const {
  if (type_ != Type::Number) wrong_type(Type::Number, type_);
  return x_;
}
const std::string& Json::as_string() const {
  if (type_ != Type::String) wrong_type(Type::String, type_);
  return s_;
}
const Json::Array& Json::as_array() const {
  if (type_ != Type::Array) wrong_type(Type::Array, type_);
  return a_;
}
const Json::Object& Json::as_object() const {
  if (type_ != Type::Object) wrong_type(Type::Object, type_);
  return o_;
}

const Json* Json::find(std::string_view key) const {
  if (type_ != Type::Object) return nullptr;
  for (const auto& m : o_)
    if (m.first == key) return &m.second;
  return nullptr;
}

const Json* Json::find_path(std::string_view path) const {
  const Json* v = this;
  while (v) {
    const auto dot = path.find('.');
    v = v->find(path.substr(0, dot));
    if (dot == std::string_view::npos) return v;
    path.remove_prefix(dot + 1);
  }
  return nullptr;
}

// ---- parser -----------------------------------------------------------------------------

namespace {

constexpr int kMaxDepth = kMaxJsonDepth;

class Parser {
 public:
  Parser(std::string_view text, const std::string& source) : t_(text), src_(source) {}

  Json document() {
    if (t_.size() > kMaxJsonBytes)
      fail_at(kMaxJsonBytes, "the document is longer than " + std::to_string(kMaxJsonBytes) +
                                 " bytes (the design reader's limit)");
    try {
      skip_ws();
      if (at_end()) fail("expected a JSON value, got end of input");
      Json v = value(0);
      skip_ws();
      if (!at_end()) fail("expected end of input after the JSON value, got " + got());
      return v;
    } catch (const std::bad_alloc&) {
      fail("out of memory reading the document");
    }
  }

 private:
  std::string_view t_;
  const std::string& src_;
  std::size_t i_ = 0;
  std::size_t values_ = 0;  // values read so far (kMaxJsonValues)

  bool at_end() const { return i_ >= t_.size(); }
  char peek() const { return t_[i_]; }

  [[noreturn]] void fail(const std::string& what) const { fail_at(i_, what); }
  [[noreturn]] void fail_at(std::size_t pos, const std::string& what) const {
    int line = 1, col = 1;
    for (std::size_t k = 0; k < pos && k < t_.size(); ++k) {
      if (t_[k] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    throw std::invalid_argument(src_ + ":" + std::to_string(line) + ":" + std::to_string(col) +
                                ": " + what);
  }
  std::string got() const {
    if (at_end()) return "end of input";
    const unsigned char c = static_cast<unsigned char>(peek());
    if (c >= 0x20 && c < 0x7f) return std::string("'") + static_cast<char>(c) + "'";
    char buf[16];
    std::snprintf(buf, sizeof buf, "byte 0x%02x", c);
    return buf;
  }

  void skip_ws() {
    while (!at_end() && (peek() == ' ' || peek() == '\t' || peek() == '\n' || peek() == '\r')) ++i_;
  }

  void expect_word(const char* w) {
    const std::size_t start = i_;
    for (const char* p = w; *p; ++p, ++i_)
      if (at_end() || peek() != *p)
        fail_at(start, std::string("expected a JSON value, got ") + describe_word(start));
  }
  std::string describe_word(std::size_t start) const {
    std::size_t e = start;
    while (e < t_.size() && e - start < 12 &&
           (std::isalnum(static_cast<unsigned char>(t_[e])) || t_[e] == '_'))
      ++e;
    if (e == start) {
      Parser q(t_, src_);
      q.i_ = start;
      return q.got();
    }
    return "'" + std::string(t_.substr(start, e - start)) + "'";
  }

  Json value(int depth) {
    if (depth >= kMaxDepth)
      fail("arrays and objects nested deeper than " + std::to_string(kMaxDepth) +
           " levels (the design reader's limit)");
    if (++values_ > kMaxJsonValues)
      fail("more than " + std::to_string(kMaxJsonValues) +
           " values in the document (the design reader's limit)");
    switch (peek()) {
      case '{':
        return object(depth);
      case '[':
        return array(depth);
      case '"':
        return Json::string(string());
      case 't':
        expect_word("true");
        return Json::boolean(true);
      case 'f':
        expect_word("false");
        return Json::boolean(false);
      case 'n':
        expect_word("null");
        return Json();
      default:
        if (peek() == '-' || (peek() >= '0' && peek() <= '9')) return number();
        fail("expected a JSON value, got " + describe_word(i_) +
             (peek() == 'N' || peek() == 'I' ? " (NaN and Infinity are not JSON)" : ""));
    }
  }

  Json object(int depth) {
    ++i_;  // '{'
    Json::Object members;
    skip_ws();
    if (!at_end() && peek() == '}') {
      ++i_;
      return Json::object(std::move(members));
    }
    for (;;) {
      skip_ws();
      if (at_end() || peek() != '"')
        fail("expected a member name (a string) in an object, got " + got());
      const std::size_t key_pos = i_;
      std::string key = string();
      for (const auto& m : members)
        if (m.first == key) fail_at(key_pos, "duplicate member name \"" + key + "\"");
      skip_ws();
      if (at_end() || peek() != ':') fail("expected ':' after the member name, got " + got());
      ++i_;
      skip_ws();
      if (at_end()) fail("expected a JSON value, got end of input");
      Json v = value(depth + 1);
      members.emplace_back(std::move(key), std::move(v));
      skip_ws();
      if (!at_end() && peek() == ',') {
        ++i_;
        skip_ws();
        if (!at_end() && peek() == '}') fail("expected a member name after ',', got '}'");
        continue;
      }
      if (!at_end() && peek() == '}') {
        ++i_;
        return Json::object(std::move(members));
      }
      fail("expected ',' or '}' after an object member, got " + got());
    }
  }

  Json array(int depth) {
    ++i_;  // '['
    Json::Array items;
    skip_ws();
    if (!at_end() && peek() == ']') {
      ++i_;
      return Json::array(std::move(items));
    }
    for (;;) {
      skip_ws();
      if (at_end()) fail("expected a JSON value, got end of input");
      items.push_back(value(depth + 1));
      skip_ws();
      if (!at_end() && peek() == ',') {
        ++i_;
        skip_ws();
        if (!at_end() && peek() == ']') fail("expected a JSON value after ',', got ']'");
        continue;
      }
      if (!at_end() && peek() == ']') {
        ++i_;
        return Json::array(std::move(items));
      }
      fail("expected ',' or ']' after an array element, got " + got());
    }
  }

  static int hex(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  }
  unsigned hex4() {
    unsigned u = 0;
    for (int k = 0; k < 4; ++k, ++i_) {
      const int h = at_end() ? -1 : hex(peek());
      if (h < 0) fail("expected 4 hex digits after \\u, got " + got());
      u = 16 * u + static_cast<unsigned>(h);
    }
    return u;
  }
  static void utf8(unsigned cp, std::string& out) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }
  // Length of the valid UTF-8 sequence starting at i_ (0 if invalid).
  std::size_t utf8_length() const {
    const auto b = [&](std::size_t k) {
      return i_ + k < t_.size() ? static_cast<unsigned char>(t_[i_ + k]) : 0u;
    };
    const unsigned c = b(0);
    const auto cont = [&](std::size_t k) { return (b(k) & 0xC0) == 0x80; };
    if (c >= 0xC2 && c <= 0xDF) return cont(1) ? 2 : 0;
    if (c >= 0xE0 && c <= 0xEF) {
      if (!cont(1) || !cont(2)) return 0;
      if (c == 0xE0 && b(1) < 0xA0) return 0;   // overlong
      if (c == 0xED && b(1) >= 0xA0) return 0;  // surrogate
      return 3;
    }
    if (c >= 0xF0 && c <= 0xF4) {
      if (!cont(1) || !cont(2) || !cont(3)) return 0;
      if (c == 0xF0 && b(1) < 0x90) return 0;
      if (c == 0xF4 && b(1) >= 0x90) return 0;
      return 4;
    }
    return 0;
  }

  std::string string() {
    const std::size_t start = i_;
    ++i_;  // '"'
    std::string out;
    for (;;) {
      if (at_end()) fail_at(start, "unterminated string");
      const unsigned char c = static_cast<unsigned char>(peek());
      if (c == '"') {
        ++i_;
        return out;
      }
      if (c < 0x20) fail("control character in a string (write it as an escape), got " + got());
      if (c == '\\') {
        ++i_;
        if (at_end()) fail_at(start, "unterminated string");
        const char e = peek();
        ++i_;
        switch (e) {
          case '"':
          case '\\':
          case '/':
            out += e;
            break;
          case 'b':
            out += '\b';
            break;
          case 'f':
            out += '\f';
            break;
          case 'n':
            out += '\n';
            break;
          case 'r':
            out += '\r';
            break;
          case 't':
            out += '\t';
            break;
          case 'u': {
            const std::size_t at = i_ - 2;
            unsigned cp = hex4();
            if (cp >= 0xDC00 && cp <= 0xDFFF) fail_at(at, "unpaired surrogate \\u escape");
            if (cp >= 0xD800 && cp <= 0xDBFF) {
              if (i_ + 1 >= t_.size() || t_[i_] != '\\' || t_[i_ + 1] != 'u')
                fail_at(at, "unpaired surrogate \\u escape");
              i_ += 2;
              const unsigned lo = hex4();
              if (lo < 0xDC00 || lo > 0xDFFF) fail_at(at, "unpaired surrogate \\u escape");
              cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
            }
            utf8(cp, out);
            break;
          }
          default:
            --i_;
            fail(
                "invalid escape in a string: expected one of \\\" \\\\ \\/ \\b \\f \\n \\r "
                "\\t \\u, got " +
                got());
        }
        continue;
      }
      if (c < 0x80) {
        out += static_cast<char>(c);
        ++i_;
        continue;
      }
      const std::size_t n = utf8_length();
      if (n == 0) fail("invalid UTF-8 in a string, got " + got());
      out.append(t_.substr(i_, n));
      i_ += n;
    }
  }

  Json number() {
    const std::size_t start = i_;
    const auto digits = [&] {
      std::size_t k = 0;
      while (!at_end() && peek() >= '0' && peek() <= '9') ++i_, ++k;
      return k;
    };
    if (peek() == '-') ++i_;
    if (at_end() || !(peek() >= '0' && peek() <= '9'))
      fail("expected a digit in a number, got " + got());
    if (peek() == '0') {
      ++i_;
      if (!at_end() && peek() >= '0' && peek() <= '9')
        fail_at(start, "a number must not start with 0 followed by digits");
    } else {
      digits();
    }
    if (!at_end() && peek() == '.') {
      ++i_;
      if (digits() == 0) fail("expected a digit after the decimal point, got " + got());
    }
    if (!at_end() && (peek() == 'e' || peek() == 'E')) {
      ++i_;
      if (!at_end() && (peek() == '+' || peek() == '-')) ++i_;
      if (digits() == 0) fail("expected a digit in the exponent, got " + got());
    }
    const std::string_view text = t_.substr(start, i_ - start);
    double x = 0.0;
    const auto r = std::from_chars(text.data(), text.data() + text.size(), x);
    if (r.ec == std::errc::result_out_of_range) {
      // a negative exponent underflows to 0 (not an error); anything else overflows
      const std::size_t e = text.find_first_of("eE");
      if (e == std::string_view::npos || text[e + 1] != '-')
        fail_at(start, "number " + std::string(text) + " is out of the range of a double");
      x = text[0] == '-' ? -0.0 : 0.0;
    } else if (r.ec != std::errc() || r.ptr != text.data() + text.size()) {
      fail_at(start, "invalid number " + std::string(text));
    }
    return Json::number(x);
  }
};

}  // namespace

Json parse_json(std::string_view text, const std::string& source) {
  return Parser(text, source).document();
}

namespace {

bool looks_like_text(const std::string& s) {
  for (char c : s) {
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') continue;
    return c == '{' || c == '[';
  }
  return false;
}

}  // namespace

std::string json_source(const std::string& text_or_path) {
  return looks_like_text(text_or_path) ? std::string("JSON text") : text_or_path;
}

Json load_json(const std::string& text_or_path) {
  if (looks_like_text(text_or_path)) return parse_json(text_or_path, "JSON text");
  if (text_or_path.empty())
    throw std::invalid_argument("design: expected JSON text or the path of a JSON file, got ''");
  std::ifstream in(text_or_path, std::ios::binary);
  if (!in) {
    const int e = errno;
    throw std::invalid_argument("cannot read design file '" + text_or_path +
                                "': " + (e ? std::strerror(e) : "cannot open"));
  }
  // at most one byte past the limit is read: parse_json names a longer file's size limit
  std::string text(kMaxJsonBytes + 1, '\0');
  in.read(&text[0], static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw std::invalid_argument("cannot read design file '" + text_or_path + "'");
  text.resize(static_cast<std::size_t>(in.gcount()));
  return parse_json(text, text_or_path);
}

// ---- fields of a design -------------------------------------------------------------------

namespace {

std::string fmt(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}

std::string describe(const Json& v) {
  switch (v.type()) {
    case Json::Type::Null:
      return "null";
    case Json::Type::Bool:
      return v.as_bool() ? "true" : "false";
    case Json::Type::Number:
      return "the number " + fmt(v.as_number());
    case Json::Type::String: {
      std::string s = v.as_string();
      if (s.size() > 40) s = s.substr(0, 37) + "...";
      return "the string \"" + s + "\"";
    }
    case Json::Type::Array:
      return "an array of " + std::to_string(v.as_array().size()) + " values";
    case Json::Type::Object:
      return "an object";
  }
  return "?";
}

// Field access on one design document; every error names the source and the field.
class Fields {
 public:
  Fields(const Json& root, std::string source) : root_(root), src_(std::move(source)) {
    if (!root.is_object())
      throw std::invalid_argument(src_ + ": expected a JSON object (the output of " +
                                  "flexjoint design ... --json), got " + describe(root));
  }
  const std::string& source() const { return src_; }

  [[noreturn]] void bad(const std::string& field, const std::string& expected,
                        const std::string& got) const {
    throw std::invalid_argument(src_ + ": field \"" + field + "\": expected " + expected +
                                ", got " + got);
  }
  [[noreturn]] void missing(const std::string& field, const std::string& expected) const {
    throw std::invalid_argument(src_ + ": field \"" + field + "\" is missing (expected " +
                                expected + ")");
  }
  const Json* find(const std::string& field) const { return root_.find_path(field); }
  const Json& get(const std::string& field, const std::string& expected) const {
    const Json* v = find(field);
    if (!v) missing(field, expected);
    return *v;
  }
  double number(const Json& v, const std::string& field, const std::string& expected) const {
    if (!v.is_number()) bad(field, expected, describe(v));
    return v.as_number();
  }
  double number(const std::string& field, const std::string& expected) const {
    return number(get(field, expected), field, expected);
  }
  std::vector<double> numbers(const Json& v, const std::string& field,
                              const std::string& expected) const {
    if (!v.is_array()) bad(field, expected, describe(v));
    std::vector<double> out;
    const auto& a = v.as_array();
    for (std::size_t k = 0; k < a.size(); ++k) {
      if (!a[k].is_number())
        bad(field, expected, describe(a[k]) + " at index " + std::to_string(k));
      out.push_back(a[k].as_number());
    }
    return out;
  }
  // A list of rows of numbers, all of one length.
  Eigen::MatrixXd matrix(const Json& v, const std::string& field,
                         const std::string& expected) const {
    if (!v.is_array()) bad(field, expected, describe(v));
    const auto& rows = v.as_array();
    std::vector<std::vector<double>> r;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      if (!rows[k].is_array())
        bad(field, expected, "row " + std::to_string(k) + " " + describe(rows[k]));
      r.push_back(numbers(rows[k], field, expected));
      if (r.back().size() != r.front().size())
        bad(field, expected,
            "rows of " + std::to_string(r.front().size()) + " and " +
                std::to_string(r.back().size()) + " values");
    }
    const Eigen::Index m = static_cast<Eigen::Index>(r.size());
    const Eigen::Index n = m ? static_cast<Eigen::Index>(r[0].size()) : 0;
    Eigen::MatrixXd M(m, n);
    for (Eigen::Index i = 0; i < m; ++i)
      for (Eigen::Index j = 0; j < n; ++j) M(i, j) = r[i][j];
    return M;
  }
  std::string string_or(const std::string& field, const std::string& dflt) const {
    const Json* v = find(field);
    if (!v) return dflt;
    if (!v->is_string()) bad(field, "a string", describe(*v));
    return v->as_string();
  }
  std::vector<std::string> warnings() const {
    std::vector<std::string> out;
    const Json* v = find("warnings");
    if (!v) return out;
    if (!v->is_array()) bad("warnings", "a list of strings", describe(*v));
    for (const auto& w : v->as_array()) {
      if (!w.is_string()) bad("warnings", "a list of strings", describe(w));
      out.push_back(w.as_string());
    }
    return out;
  }

 private:
  const Json& root_;
  std::string src_;
};

std::string dims(const Eigen::MatrixXd& M) {
  return std::to_string(M.rows()) + " x " + std::to_string(M.cols());
}

// A vector given as an n x 1 (column) or 1 x n (row) matrix or a flat list of n numbers.
Eigen::VectorXd ss_vector(const Fields& f, const Json& v, const std::string& field, Eigen::Index n,
                          bool column) {
  const std::string expected =
      column ? "a column of " + std::to_string(n) +
                   " numbers ([[b1], [b2], ...], one per "
                   "state of A)"
             : "a row of " + std::to_string(n) + " numbers ([[c1, c2, ...]], one per state of A)";
  if (!v.is_array()) f.bad(field, expected, describe(v));
  const auto& a = v.as_array();
  const bool flat = !a.empty() && a[0].is_number();
  Eigen::VectorXd out(n);
  if (flat || a.empty()) {
    const std::vector<double> x = f.numbers(v, field, expected);
    if (static_cast<Eigen::Index>(x.size()) != n)
      f.bad(field, expected, std::to_string(x.size()) + " numbers");
    for (Eigen::Index i = 0; i < n; ++i) out[i] = x[i];
    return out;
  }
  const Eigen::MatrixXd M = f.matrix(v, field, expected);
  if (column && M.rows() == n && M.cols() == 1) return M.col(0);
  if (!column && M.rows() == 1 && M.cols() == n) return M.row(0).transpose();
  if (n == 0 && M.size() == 0) return out;
  f.bad(field, expected, "a " + dims(M) + " matrix");
}

DiscreteSS ss_from_fields(const Fields& f, const Json& v, const std::string& field) {
  const std::string what =
      "a discrete filter: {\"A\", \"B\", \"C\", \"D\"} (state space) or {\"num\", \"den\"} "
      "(transfer function in z)";
  if (!v.is_object()) f.bad(field, what, describe(v));
  if (const Json* Aj = v.find("A")) {
    const std::string fa = field + ".A";
    const std::string ea = "a square matrix (a list of rows of numbers; [] for a static gain)";
    const Eigen::MatrixXd Am = f.matrix(*Aj, fa, ea);
    if (Am.rows() != Am.cols()) f.bad(fa, ea, "a " + dims(Am) + " matrix");
    const Eigen::Index n = Am.rows();
    if (n > kMaxFilterOrder)
      f.bad(fa, "at most " + std::to_string(kMaxFilterOrder) + " states (the reader's limit)",
            "a " + dims(Am) + " matrix");
    for (const char* k : {"B", "C", "D"})
      if (!v.find(k))
        f.missing(field + "." + k, std::string("the ") + k + " of the state-space filter");
    const Eigen::VectorXd B = ss_vector(f, *v.find("B"), field + ".B", n, true);
    const Eigen::VectorXd C = ss_vector(f, *v.find("C"), field + ".C", n, false);
    const Json& Dj = *v.find("D");
    const std::string ed = "the direct feedthrough: a number or [[d]]";
    double D = 0.0;
    if (Dj.is_number()) {
      D = Dj.as_number();
    } else {
      const Eigen::MatrixXd Dm = f.matrix(Dj, field + ".D", ed);
      if (Dm.rows() != 1 || Dm.cols() != 1) f.bad(field + ".D", ed, "a " + dims(Dm) + " matrix");
      D = Dm(0, 0);
    }
    return DiscreteSS(Am, B, C.transpose(), D);
  }
  if (!v.find("num") && !v.find("den")) f.missing(field + ".A", what);
  const std::string en = "coefficients, highest power of z first";
  const auto member = [&](const char* k) -> const Json& {
    const Json* m = v.find(k);
    if (!m) f.missing(field + "." + k, en);
    return *m;
  };
  std::vector<double> num = f.numbers(member("num"), field + ".num", en);
  std::vector<double> den = f.numbers(member("den"), field + ".den", en);
  if (den.empty() || den[0] == 0.0)
    f.bad(field + ".den", "a non-zero leading coefficient",
          den.empty() ? std::string("no coefficients") : std::string("0"));
  std::size_t lead = 0;
  while (lead + 1 < num.size() && num[lead] == 0.0) ++lead;
  num.erase(num.begin(), num.begin() + static_cast<std::ptrdiff_t>(lead));
  if (num.empty()) f.bad(field + ".num", "at least one coefficient", "none");
  if (num.size() > den.size())
    f.bad(field + ".num",
          "a proper filter (no more coefficients than den's " + std::to_string(den.size()) + ")",
          std::to_string(num.size()) + " coefficients");
  if (static_cast<Eigen::Index>(den.size()) > kMaxFilterOrder + 1)
    f.bad(field + ".den",
          "at most " + std::to_string(kMaxFilterOrder + 1) + " coefficients (order " +
              std::to_string(kMaxFilterOrder) + ", the reader's limit)",
          std::to_string(den.size()) + " coefficients");
  // controllable canonical form of (b0 z^n + ... + bn) / (z^n + a1 z^(n-1) + ... + an)
  const Eigen::Index n = static_cast<Eigen::Index>(den.size()) - 1;
  const double a0 = den[0];
  std::vector<double> b(den.size(), 0.0);
  for (std::size_t k = 0; k < num.size(); ++k) b[den.size() - num.size() + k] = num[k] / a0;
  if (n == 0) return DiscreteSS::gain(b[0]);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd B = Eigen::VectorXd::Zero(n);
  Eigen::RowVectorXd C(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double aj = den[static_cast<std::size_t>(j) + 1] / a0;
    A(0, j) = -aj;
    C[j] = b[static_cast<std::size_t>(j) + 1] - aj * b[0];
    if (j > 0) A(j, j - 1) = 1.0;
  }
  B[0] = 1.0;
  return DiscreteSS(A, B, C, b[0]);
}

double ts_of(const Fields& f) {
  const std::string e = "the sampling period [s] (> 0): design with --ts";
  const double ts = f.number("ts", e);
  if (!(ts > 0.0) || !std::isfinite(ts)) f.bad("ts", e, fmt(ts));
  return ts;
}

bool agree(double a, double b) { return std::fabs(a - b) <= 1e-9 * std::fmax(std::fabs(a), 1.0); }

}  // namespace

DiscreteSS discrete_ss_from_json(const Json& filter, const std::string& field,
                                 const std::string& source) {
  // the filter itself is the "document"; field names are relative to `field`
  Json wrapper = Json::object({{field, filter}});
  Fields f(wrapper, source);
  return ss_from_fields(f, *wrapper.find(field), field);
}

DiscreteSS discrete_ss_from_json(const std::string& text_or_path, const std::string& field) {
  const Json doc = load_json(text_or_path);
  Fields f(doc, json_source(text_or_path));
  return ss_from_fields(
      f, f.get(field, "a discrete filter ({\"A\", \"B\", \"C\", \"D\"} or {\"num\", \"den\"})"),
      field);
}

double design_ts(const Json& design, const std::string& source) {
  return ts_of(Fields(design, source));
}

int design_period_steps(double ts, double h) {
  if (!(ts > 0.0) || !std::isfinite(ts))
    throw std::invalid_argument("design_period_steps: ts = " + fmt(ts) + ", expected > 0 [s]");
  if (!(h > 0.0) || !std::isfinite(h))
    throw std::invalid_argument("design_period_steps: h = " + fmt(h) + ", expected > 0 [s]");
  const double r = ts / h;
  const double k = std::round(r);
  if (k < 1.0 || std::fabs(r - k) > 1e-9 * r || k > 1e9)
    throw std::invalid_argument("design_period_steps: the design's ts = " + fmt(ts) +
                                " s is not an integer multiple of the physics step h = " + fmt(h) +
                                " s (ts / h = " + fmt(r) + ")");
  return static_cast<int>(k);
}

// ---- motor-side DOB -----------------------------------------------------------------------

MotorDobDesign motor_dob_design_from_json(const Json& design, const MotorDobOptions& opt,
                                          const std::string& source) {
  const Fields f(design, source);
  MotorDobDesign d;
  const std::string kim =
      "of a Kim & Chung design: flexjoint design dob|qfilter --q kim:ORDER --ts TS --json";
  d.c1 = f.number("c1", "a number, the gain on the velocity error [N m s/rad] " + kim);
  if (f.find("ss.c"))
    d.C0 = ss_from_fields(f, *f.find("ss.c"), "ss.c");
  else if (f.find("c_z"))
    d.C0 = ss_from_fields(f, *f.find("c_z"), "c_z");
  else
    f.missing("ss.c", "C0(z) as a state-space filter (or \"c_z\" as num/den) " + kim);
  d.ts = ts_of(f);
  d.q_spec = f.string_or("q_spec", "");
  if (const Json* t = f.find("tau")) d.tau = f.number(*t, "tau", "a number [s]");
  d.warnings = f.warnings();

  if (const Json* pn = f.find("pn")) {
    const std::string e =
        "the nominal motor 1 / (B_n s^2 + D_n s): {\"num\": [b], \"den\": [a2, a1, 0]}";
    if (!pn->is_object()) f.bad("pn", e, describe(*pn));
    const std::vector<double> num = f.numbers(f.get("pn.num", e), "pn.num", e);
    const std::vector<double> den = f.numbers(f.get("pn.den", e), "pn.den", e);
    if (num.size() != 1 || !(num[0] != 0.0))
      f.bad("pn.num", e, std::to_string(num.size()) + " coefficients");
    if (den.size() != 3 || den[2] != 0.0)
      f.bad("pn.den", e,
            den.size() == 3 ? "a constant term " + fmt(den[2])
                            : std::to_string(den.size()) + " coefficients");
    d.Bn = den[0] / num[0];
    d.Dn = den[1] / num[0];
    if (!(d.Bn > 0.0)) f.bad("pn", "a positive B_n", "B_n = " + fmt(d.Bn));
    if (!(d.Dn >= 0.0)) f.bad("pn", "a non-negative D_n", "D_n = " + fmt(d.Dn));
    if (opt.Bn && !agree(*opt.Bn, d.Bn))
      f.bad("pn", "B_n = MotorDobOptions::Bn = " + fmt(*opt.Bn), "B_n = " + fmt(d.Bn));
    if (opt.Dn && !agree(*opt.Dn, d.Dn))
      f.bad("pn", "D_n = MotorDobOptions::Dn = " + fmt(*opt.Dn), "D_n = " + fmt(d.Dn));
  } else {
    if (!opt.Bn || !opt.Dn)
      f.missing("pn",
                "the nominal motor 1 / (B_n s^2 + D_n s) of flexjoint design dob; for a "
                "flexjoint design qfilter design give MotorDobOptions::Bn and ::Dn, the "
                "--bn and --dn it was designed with");
    d.Bn = *opt.Bn;
    d.Dn = *opt.Dn;
    if (!(d.Bn > 0.0))
      throw std::invalid_argument(source + ": MotorDobOptions::Bn = " + fmt(d.Bn) +
                                  ", expected > 0 [kg m^2]");
    if (!(d.Dn >= 0.0))
      throw std::invalid_argument(source + ": MotorDobOptions::Dn = " + fmt(d.Dn) +
                                  ", expected >= 0 [N m s/rad]");
  }
  return d;
}

MotorDobDesign motor_dob_design_from_json(const std::string& text_or_path,
                                          const MotorDobOptions& opt) {
  return motor_dob_design_from_json(load_json(text_or_path), opt, json_source(text_or_path));
}

std::shared_ptr<MotorDOB> make_motor_dob(std::shared_ptr<Block> inner,
                                         const std::vector<MotorDobDesign>& joints,
                                         const MotorDobOptions& opt) {
  if (!inner) throw std::invalid_argument("make_motor_dob: inner: expected a block, got null");
  const int n = static_cast<int>(joints.size());
  if (n != inner->n())
    throw std::invalid_argument("make_motor_dob: " + std::to_string(n) +
                                " designs, expected one per joint of the inner block (" +
                                std::to_string(inner->n()) + ")");
  Vec Bn(n), Dn(n), c1(n);
  std::vector<DiscreteSS> C0;
  for (int i = 0; i < n; ++i) {
    const MotorDobDesign& d = joints[static_cast<std::size_t>(i)];
    if (!agree(d.ts, joints[0].ts))
      throw std::invalid_argument("make_motor_dob: joint " + std::to_string(i) +
                                  "'s design has ts = " + fmt(d.ts) + " s, joint 0's " +
                                  fmt(joints[0].ts) + " s (expected one period)");
    Bn[i] = d.Bn;
    Dn[i] = d.Dn;
    c1[i] = d.c1;
    C0.push_back(d.C0);
  }
  if (!(opt.passivity_eps >= 0.0))
    throw std::invalid_argument("make_motor_dob: passivity_eps = " + fmt(opt.passivity_eps) +
                                ", expected >= 0 [rad/s]");
  return std::make_shared<MotorDOB>(std::move(inner), Bn, Dn, std::move(C0), c1,
                                    opt.estimated_feedback, Vec::Constant(n, opt.passivity_eps));
}

std::shared_ptr<MotorDOB> motor_dob_from_json(std::shared_ptr<Block> inner,
                                              const std::string& text_or_path,
                                              const MotorDobOptions& opt) {
  if (!inner) throw std::invalid_argument("motor_dob_from_json: inner: expected a block, got null");
  const MotorDobDesign d = motor_dob_design_from_json(text_or_path, opt);
  const std::size_t n = static_cast<std::size_t>(inner->n());
  return make_motor_dob(std::move(inner), std::vector<MotorDobDesign>(n, d), opt);
}

// ---- classic DOB ----------------------------------------------------------------------------

ClassicDobDesign classic_dob_design_from_json(const Json& design, const std::string& source) {
  const Fields f(design, source);
  if (const Json* imp = f.find("pn_inv_q_improper")) {
    if (!imp->is_bool()) f.bad("pn_inv_q_improper", "true or false", describe(*imp));
    if (imp->as_bool())
      f.bad("pn_inv_q_improper",
            "false: the classic DOB runs a proper Pn^-1 Q(z) (a Kim & Chung design runs "
            "C(z) in the motor-side DOB: motor_dob_from_json)",
            "true");
  }
  const std::string of = " of flexjoint design dob ... --ts TS --json";
  ClassicDobDesign d;
  d.q = ss_from_fields(f, f.get("ss.q", "Q(z) as a state-space filter" + of), "ss.q");
  d.pn_inv_q = ss_from_fields(f, f.get("ss.pn_inv_q", "Pn^-1 Q(z) as a state-space filter" + of),
                              "ss.pn_inv_q");
  d.ts = ts_of(f);
  d.q_spec = f.string_or("q_spec", "");
  if (const Json* t = f.find("tau")) d.tau = f.number(*t, "tau", "a number [s]");
  d.warnings = f.warnings();
  return d;
}

ClassicDobDesign classic_dob_design_from_json(const std::string& text_or_path) {
  return classic_dob_design_from_json(load_json(text_or_path), json_source(text_or_path));
}

std::shared_ptr<ClassicDOB> classic_dob_from_json(std::shared_ptr<Block> outer,
                                                  const std::string& text_or_path,
                                                  bool measure_link) {
  if (!outer)
    throw std::invalid_argument("classic_dob_from_json: outer: expected a block, got null");
  const ClassicDobDesign d = classic_dob_design_from_json(text_or_path);
  const std::size_t n = static_cast<std::size_t>(outer->n());
  return std::make_shared<ClassicDOB>(std::move(outer), std::vector<DiscreteSS>(n, d.pn_inv_q),
                                      std::vector<DiscreteSS>(n, d.q), measure_link);
}

}  // namespace flexjoint
