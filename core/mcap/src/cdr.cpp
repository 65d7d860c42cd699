#include "coop/mcap/cdr.hpp"

#include <cctype>
#include <cstdio>
#include <cstring>
#include <map>

#include "coop/mcap/records.hpp"

namespace coop::mcap {

namespace {

enum class Kind {
  kBool,
  kChar,
  kOctet,
  kI8,
  kU8,
  kI16,
  kU16,
  kI32,
  kU32,
  kI64,
  kU64,
  kF32,
  kF64,
  kString,
  kEnum,
  kStruct,
  kSequence,
  kArray
};

struct Type {
  Kind kind = Kind::kI32;
  std::string name;                  ///< struct or enum, fully scoped
  std::shared_ptr<const Type> elem;  ///< sequence or array element
  std::vector<std::uint64_t> dims;   ///< array dimensions
};
using TypePtr = std::shared_ptr<const Type>;

struct Field {
  std::string name;
  TypePtr type;
};

struct Token {
  enum Kind { kIdent, kNumber, kPunct, kString, kEnd } kind = kEnd;
  std::string text;
  int line = 0;
};

std::vector<Token> tokenize(const std::string& s) {
  std::vector<Token> out;
  int line = 1;
  std::size_t i = 0;
  bool line_start = true;
  while (i < s.size()) {
    const char c = s[i];
    if (c == '\n') {
      ++line;
      ++i;
      line_start = true;
      continue;
    }
    if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
      continue;
    }
    if (c == '#' && line_start) {  // preprocessor line (#include, #pragma): not needed here
      while (i < s.size() && s[i] != '\n') {
        ++i;
      }
      continue;
    }
    line_start = false;
    if (s.compare(i, 2, "//") == 0) {
      while (i < s.size() && s[i] != '\n') {
        ++i;
      }
      continue;
    }
    if (s.compare(i, 2, "/*") == 0) {
      const std::size_t end = s.find("*/", i + 2);
      const std::size_t stop = end == std::string::npos ? s.size() : end + 2;
      for (; i < stop; ++i) {
        line += s[i] == '\n' ? 1 : 0;
      }
      continue;
    }
    Token t;
    t.line = line;
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      std::size_t j = i;
      while (j < s.size() && (std::isalnum(static_cast<unsigned char>(s[j])) || s[j] == '_')) {
        ++j;
      }
      t.kind = Token::kIdent;
      t.text = s.substr(i, j - i);
      i = j;
    } else if (std::isdigit(static_cast<unsigned char>(c))) {
      std::size_t j = i;
      while (j < s.size() && (std::isalnum(static_cast<unsigned char>(s[j])) || s[j] == '.')) {
        ++j;
      }
      t.kind = Token::kNumber;
      t.text = s.substr(i, j - i);
      i = j;
    } else if (c == '"') {
      std::size_t j = i + 1;
      while (j < s.size() && s[j] != '"') {
        j += s[j] == '\\' ? 2 : 1;
      }
      t.kind = Token::kString;
      t.text = s.substr(i + 1, std::min(j, s.size()) - i - 1);
      i = std::min(j + 1, s.size());
    } else if (s.compare(i, 2, "::") == 0) {
      t.kind = Token::kPunct;
      t.text = "::";
      i += 2;
    } else {
      t.kind = Token::kPunct;
      t.text = std::string(1, c);
      ++i;
    }
    out.push_back(std::move(t));
  }
  Token end;
  end.line = line;
  out.push_back(end);
  return out;
}

TypePtr primitive(Kind k) {
  auto t = std::make_shared<Type>();
  t->kind = k;
  return t;
}

class Parser {
 public:
  explicit Parser(const std::string& idl) : tokens_(tokenize(idl)) {}

  void parse() { definitions(/*until_brace=*/false); }

  std::map<std::string, std::vector<Field>> structs;
  std::map<std::string, std::vector<std::string>> enums;

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw Error("IDL line " + std::to_string(peek().line) + ": " + what + " (at '" + peek().text +
                "')");
  }
  const Token& peek(std::size_t ahead = 0) const {
    return tokens_[std::min(pos_ + ahead, tokens_.size() - 1)];
  }
  Token next() {
    Token t = peek();
    if (pos_ < tokens_.size() - 1) {
      ++pos_;
    }
    return t;
  }
  bool is(const std::string& text) const {
    return peek().kind != Token::kEnd && peek().kind != Token::kString && peek().text == text;
  }
  bool accept(const std::string& text) {
    if (is(text)) {
      next();
      return true;
    }
    return false;
  }
  void expect(const std::string& text) {
    if (!accept(text)) {
      fail("expected '" + text + "'");
    }
  }
  std::string ident() {
    if (peek().kind != Token::kIdent) {
      fail("expected a name");
    }
    return next().text;
  }
  std::string scoped_name() {
    std::string name;
    if (accept("::")) {
      name = "::";
    }
    name += ident();
    while (accept("::")) {
      name += "::" + ident();
    }
    return name;
  }
  std::string scope() const {
    std::string s;
    for (const std::string& m : scope_) {
      s += m + "::";
    }
    return s;
  }
  /// Candidate full names of `name` seen from the current scope, innermost first.
  std::vector<std::string> candidates(const std::string& name) const {
    if (name.rfind("::", 0) == 0) {
      return {name.substr(2)};
    }
    std::vector<std::string> out;
    for (std::size_t n = scope_.size() + 1; n-- > 0;) {
      std::string prefix;
      for (std::size_t i = 0; i < n; ++i) {
        prefix += scope_[i] + "::";
      }
      out.push_back(prefix + name);
    }
    return out;
  }

  void skip_annotations() {
    while (accept("@")) {
      scoped_name();
      if (accept("(")) {
        int depth = 1;
        while (depth > 0 && peek().kind != Token::kEnd) {
          depth += is("(") ? 1 : is(")") ? -1 : 0;
          next();
        }
      }
    }
  }

  std::uint64_t integer() {
    if (peek().kind == Token::kNumber) {
      const std::string text = next().text;
      try {
        return std::stoull(text, nullptr, 0);
      } catch (const std::exception&) {
        fail("'" + text + "' is not an integer");
      }
    }
    const std::string name = scoped_name();
    for (const std::string& c : candidates(name)) {
      const auto it = consts_.find(c);
      if (it != consts_.end()) {
        return it->second;
      }
    }
    fail("unknown constant '" + name + "'");
  }

  TypePtr type_spec() {
    const std::string word = peek().kind == Token::kIdent ? peek().text : "";
    static const std::map<std::string, Kind> kSimple = {
        {"float", Kind::kF32},  {"double", Kind::kF64},  {"boolean", Kind::kBool},
        {"char", Kind::kChar},  {"octet", Kind::kOctet}, {"int8", Kind::kI8},
        {"uint8", Kind::kU8},   {"int16", Kind::kI16},   {"uint16", Kind::kU16},
        {"int32", Kind::kI32},  {"uint32", Kind::kU32},  {"int64", Kind::kI64},
        {"uint64", Kind::kU64}, {"byte", Kind::kOctet}};
    if (const auto it = kSimple.find(word); it != kSimple.end()) {
      next();
      return primitive(it->second);
    }
    if (accept("unsigned")) {
      if (accept("short")) {
        return primitive(Kind::kU16);
      }
      expect("long");
      return primitive(accept("long") ? Kind::kU64 : Kind::kU32);
    }
    if (accept("short")) {
      return primitive(Kind::kI16);
    }
    if (accept("long")) {
      if (is("double")) {
        fail("long double is not supported");
      }
      return primitive(accept("long") ? Kind::kI64 : Kind::kI32);
    }
    if (accept("string")) {
      if (accept("<")) {
        integer();
        expect(">");
      }
      return primitive(Kind::kString);
    }
    if (accept("sequence")) {
      expect("<");
      auto t = std::make_shared<Type>();
      t->kind = Kind::kSequence;
      t->elem = type_spec();
      if (accept(",")) {
        integer();
      }
      expect(">");
      return t;
    }
    if (word == "wstring" || word == "wchar" || word == "map" || word == "any" || word == "fixed") {
      fail("'" + word + "' is not supported");
    }
    const std::string name = scoped_name();
    for (const std::string& c : candidates(name)) {
      if (const auto it = typedefs_.find(c); it != typedefs_.end()) {
        return it->second;
      }
      if (structs.count(c) != 0 || enums.count(c) != 0) {
        auto t = std::make_shared<Type>();
        t->kind = structs.count(c) != 0 ? Kind::kStruct : Kind::kEnum;
        t->name = c;
        return t;
      }
    }
    fail("unknown type '" + name + "'");
  }

  /// `name [N][M]...` applied to `base`.
  std::pair<std::string, TypePtr> declarator(const TypePtr& base) {
    const std::string name = ident();
    std::vector<std::uint64_t> dims;
    while (accept("[")) {
      dims.push_back(integer());
      expect("]");
    }
    if (dims.empty()) {
      return {name, base};
    }
    auto t = std::make_shared<Type>();
    t->kind = Kind::kArray;
    t->elem = base;
    t->dims = dims;
    return {name, t};
  }

  void definitions(bool until_brace) {
    while (peek().kind != Token::kEnd && !(until_brace && is("}"))) {
      skip_annotations();
      if (accept("module")) {
        scope_.push_back(ident());
        expect("{");
        definitions(true);
        expect("}");
        scope_.pop_back();
      } else if (accept("struct")) {
        const std::string name = scope() + ident();
        if (is(";")) {  // forward declaration
          next();
          continue;
        }
        if (is(":")) {
          fail("struct inheritance is not supported");
        }
        expect("{");
        std::vector<Field> fields;
        while (!is("}")) {
          skip_annotations();
          const TypePtr base = type_spec();
          do {
            auto [field, type] = declarator(base);
            fields.push_back({field, type});
          } while (accept(","));
          expect(";");
        }
        expect("}");
        structs[name] = std::move(fields);
      } else if (accept("enum")) {
        const std::string name = scope() + ident();
        expect("{");
        std::vector<std::string> members;
        do {
          skip_annotations();
          members.push_back(ident());
        } while (accept(","));
        expect("}");
        enums[name] = std::move(members);
      } else if (accept("const")) {
        const TypePtr t = type_spec();
        const std::string name = scope() + ident();
        expect("=");
        // Only integer constants matter (bounds, array sizes); other values are skipped.
        const bool integral =
            t->kind != Kind::kString && t->kind != Kind::kF32 && t->kind != Kind::kF64;
        if (integral && peek().kind == Token::kNumber) {
          consts_[name] = integer();
        }
        while (!is(";") && peek().kind != Token::kEnd) {
          next();
        }
      } else if (accept("typedef")) {
        const TypePtr base = type_spec();
        auto [name, type] = declarator(base);
        typedefs_[scope() + name] = type;
      } else if (is(";")) {
        // empty declaration
      } else {
        fail("expected module, struct, enum, const or typedef");
      }
      expect(";");
    }
  }

  std::vector<Token> tokens_;
  std::size_t pos_ = 0;
  std::vector<std::string> scope_;
  std::map<std::string, std::uint64_t> consts_;
  std::map<std::string, TypePtr> typedefs_;
};

std::string format_double(double v, int digits) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

/// Reads plain CDR; alignment is relative to the end of the encapsulation header.
class CdrIn {
 public:
  CdrIn(const std::uint8_t* data, std::size_t size, bool little)
      : data_(data), size_(size), little_(little) {}

  std::uint64_t uint(std::size_t n) {
    align(n);
    need(n);
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint64_t b = data_[pos_ + i];
      v |= little_ ? b << (8 * i) : b << (8 * (n - 1 - i));
    }
    pos_ += n;
    return v;
  }
  std::string text(std::size_t n) {
    need(n);
    std::string s(reinterpret_cast<const char*>(data_ + pos_), n);
    pos_ += n;
    return s;
  }
  std::size_t remaining() const { return size_ - pos_; }

 private:
  void align(std::size_t n) {
    const std::size_t rel = pos_ - 4;
    pos_ = 4 + (rel + n - 1) / n * n;
  }
  void need(std::size_t n) const {
    if (pos_ > size_ || n > size_ - pos_) {
      throw Error("CDR sample ends early (" + std::to_string(size_) + " bytes)");
    }
  }
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 4;
  bool little_;
};

std::uint64_t element_count(const Type& t) {
  std::uint64_t n = 1;
  for (const std::uint64_t d : t.dims) {
    n *= d;
  }
  return n;
}

}  // namespace

struct CdrSchema::Impl {
  std::map<std::string, std::vector<Field>> structs;
  std::map<std::string, std::vector<std::string>> enums;
  TypePtr root;
  std::vector<std::string> columns;

  void add_columns(const Type& t, const std::string& prefix) {
    if (t.kind == Kind::kStruct) {
      for (const Field& f : structs.at(t.name)) {
        add_columns(*f.type, prefix.empty() ? f.name : prefix + "." + f.name);
      }
    } else if (t.kind == Kind::kArray) {
      const std::uint64_t n = element_count(t);
      for (std::uint64_t i = 0; i < n; ++i) {
        std::string index;
        std::uint64_t rest = i;
        for (std::size_t d = t.dims.size(); d-- > 0;) {
          index = "[" + std::to_string(rest % t.dims[d]) + "]" + index;
          rest /= t.dims[d];
        }
        add_columns(*t.elem, prefix + index);
      }
    } else {
      columns.push_back(prefix);
    }
  }

  void decode_columns(const Type& t, CdrIn& in, std::vector<std::string>& out) const {
    if (t.kind == Kind::kStruct) {
      for (const Field& f : structs.at(t.name)) {
        decode_columns(*f.type, in, out);
      }
    } else if (t.kind == Kind::kArray) {
      const std::uint64_t n = element_count(t);
      for (std::uint64_t i = 0; i < n; ++i) {
        decode_columns(*t.elem, in, out);
      }
    } else {
      out.push_back(render(t, in));
    }
  }

  std::string render(const Type& t, CdrIn& in) const {
    switch (t.kind) {
      case Kind::kBool:
        return in.uint(1) != 0 ? "1" : "0";
      case Kind::kChar:
        return std::string(1, static_cast<char>(in.uint(1)));
      case Kind::kOctet:
      case Kind::kU8:
        return std::to_string(in.uint(1));
      case Kind::kI8:
        return std::to_string(static_cast<std::int8_t>(in.uint(1)));
      case Kind::kI16:
        return std::to_string(static_cast<std::int16_t>(in.uint(2)));
      case Kind::kU16:
        return std::to_string(in.uint(2));
      case Kind::kI32:
        return std::to_string(static_cast<std::int32_t>(in.uint(4)));
      case Kind::kU32:
        return std::to_string(in.uint(4));
      case Kind::kI64:
        return std::to_string(static_cast<std::int64_t>(in.uint(8)));
      case Kind::kU64:
        return std::to_string(in.uint(8));
      case Kind::kF32: {
        const auto bits = static_cast<std::uint32_t>(in.uint(4));
        float v;
        std::memcpy(&v, &bits, 4);
        return format_double(v, 9);
      }
      case Kind::kF64: {
        const std::uint64_t bits = in.uint(8);
        double v;
        std::memcpy(&v, &bits, 8);
        return format_double(v, 17);
      }
      case Kind::kString: {
        const auto n = static_cast<std::size_t>(in.uint(4));
        std::string s = in.text(n);
        if (!s.empty() && s.back() == '\0') {
          s.pop_back();
        }
        return s;
      }
      case Kind::kEnum: {
        const std::uint64_t v = in.uint(4);
        const auto& names = enums.at(t.name);
        return v < names.size() ? names[v] : std::to_string(v);
      }
      case Kind::kSequence:
      case Kind::kArray: {
        const std::uint64_t n = t.kind == Kind::kArray ? element_count(t) : in.uint(4);
        if (t.kind == Kind::kSequence && n > in.remaining()) {
          throw Error("CDR sequence of " + std::to_string(n) + " elements exceeds the sample");
        }
        std::string s = "[";
        for (std::uint64_t i = 0; i < n; ++i) {
          s += (i ? " " : "") + render(*t.elem, in);
        }
        return s + "]";
      }
      case Kind::kStruct: {
        std::string s = "{";
        bool first = true;
        for (const Field& f : structs.at(t.name)) {
          s += (first ? "" : " ") + f.name + "=" + render(*f.type, in);
          first = false;
        }
        return s + "}";
      }
    }
    return {};
  }
};

CdrSchema::CdrSchema(const std::string& idl, const std::string& type)
    : impl_(std::make_unique<Impl>()) {
  Parser parser(idl);
  parser.parse();
  impl_->structs = std::move(parser.structs);
  impl_->enums = std::move(parser.enums);
  const std::string name = type.rfind("::", 0) == 0 ? type.substr(2) : type;
  if (impl_->structs.count(name) == 0) {
    throw Error("schema has no struct '" + type + "'");
  }
  auto root = std::make_shared<Type>();
  root->kind = Kind::kStruct;
  root->name = name;
  impl_->root = root;
  impl_->add_columns(*root, "");
}

CdrSchema::~CdrSchema() = default;
CdrSchema::CdrSchema(CdrSchema&&) noexcept = default;
CdrSchema& CdrSchema::operator=(CdrSchema&&) noexcept = default;

const std::vector<std::string>& CdrSchema::columns() const { return impl_->columns; }

std::vector<std::string> CdrSchema::decode(const std::uint8_t* data, std::size_t size) const {
  if (size < 4 || data[0] != 0x00 || (data[1] != 0x00 && data[1] != 0x01)) {
    throw Error("not a plain CDR sample (encapsulation must be CDR_BE or CDR_LE)");
  }
  CdrIn in(data, size, data[1] == 0x01);
  std::vector<std::string> out;
  out.reserve(impl_->columns.size());
  impl_->decode_columns(*impl_->root, in, out);
  return out;
}

}  // namespace coop::mcap
