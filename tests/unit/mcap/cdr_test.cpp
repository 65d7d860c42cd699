// Schema-driven decoding of plain CDR samples (the CSV export) from handcrafted bytes.
#include "coop/mcap/cdr.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "coop/mcap/omgidl.hpp"
#include "coop/mcap/records.hpp"

namespace coop::mcap {
namespace {

const char* kIdl = R"(
// comment
#include "elsewhere.idl"
module coop {
  const unsigned long kMax = 4;
  enum Mode { A, B, C };
  struct V { double x; double y; };
  typedef V Point;
  struct S {
    @key unsigned long robot_id;
    boolean flag;
    double d;             /* aligned to 8 after the boolean */
    string<8> name;
    Mode mode;
    Point v;
    float arr[2];
    sequence<V, kMax> pts;
    short s;
    long long ll;
  };
};
)";

/// Little-endian CDR with alignment relative to the end of the 4-byte encapsulation.
class Cdr {
 public:
  Cdr() : b_{0x00, 0x01, 0x00, 0x00} {}
  template <class T>
  Cdr& put(T v) {
    while ((b_.size() - 4) % sizeof(T) != 0) {
      b_.push_back(0xEE);  // padding: garbage on purpose
    }
    std::uint8_t raw[sizeof(T)];
    std::memcpy(raw, &v, sizeof(T));
    b_.insert(b_.end(), raw, raw + sizeof(T));
    return *this;
  }
  Cdr& str(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size() + 1));
    b_.insert(b_.end(), s.begin(), s.end());
    b_.push_back(0);
    return *this;
  }
  const std::vector<std::uint8_t>& bytes() const { return b_; }

 private:
  std::vector<std::uint8_t> b_;
};

std::vector<std::uint8_t> sample() {
  Cdr c;
  c.put<std::uint32_t>(7).put<std::uint8_t>(1).put<double>(1.5).str("ab").put<std::uint32_t>(2);
  c.put<double>(2.0).put<double>(-3.0).put<float>(0.5f).put<float>(0.25f);
  c.put<std::uint32_t>(2).put<double>(1).put<double>(2).put<double>(3).put<double>(4);
  c.put<std::int16_t>(-2).put<std::int64_t>(-5);
  return c.bytes();
}

TEST(CdrSchema, ColumnsFlattenStructsAndFixedArrays) {
  const CdrSchema s(kIdl, "coop::S");
  const std::vector<std::string> expected = {"robot_id", "flag",   "d",      "name", "mode", "v.x",
                                             "v.y",      "arr[0]", "arr[1]", "pts",  "s",    "ll"};
  EXPECT_EQ(s.columns(), expected);
}

TEST(CdrSchema, DecodesEveryKindWithAlignment) {
  const CdrSchema s(kIdl, "::coop::S");
  const auto b = sample();
  const std::vector<std::string> expected = {
      "7", "1", "1.5", "ab", "C", "2", "-3", "0.5", "0.25", "[{x=1 y=2} {x=3 y=4}]", "-2", "-5"};
  EXPECT_EQ(s.decode(b.data(), b.size()), expected);
}

TEST(CdrSchema, ShortSampleAndWrongEncapsulationAreErrors) {
  const CdrSchema s(kIdl, "coop::S");
  auto b = sample();
  EXPECT_THROW(s.decode(b.data(), b.size() - 1), Error);
  b[1] = 0x07;  // not CDR_LE / CDR_BE
  EXPECT_THROW(s.decode(b.data(), b.size()), Error);
}

TEST(CdrSchema, UnknownTypesAndUnsupportedConstructsNameTheLine) {
  try {
    CdrSchema("module m {\n struct A { Missing x; };\n};", "m::A");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("IDL line 2: unknown type 'Missing'"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(CdrSchema("module m { union U switch (long) { case 1: long a; }; };", "m::U"),
               Error);
  EXPECT_THROW(CdrSchema("module m { struct A { long a; }; };", "m::B"), Error);
}

TEST(CdrSchema, AcceptsEveryStructOfTheProjectIdl) {
  std::map<std::string, std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(COOP_IDL_DIR)) {
    if (entry.path().extension() == ".idl") {
      std::ifstream in(entry.path());
      std::stringstream text;
      text << in.rdbuf();
      files[entry.path().filename().string()] = text.str();
    }
  }
  ASSERT_FALSE(files.empty());
  int structs = 0;
  for (const auto& [file, text] : files) {
    const std::string schema = omgidl_schema(file, files);
    const std::regex re(R"(struct\s+(\w+)\s*\{)");
    for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
         ++it) {
      const std::string type = "coop::" + (*it)[1].str();
      EXPECT_NO_THROW({
        const CdrSchema s(schema, type);
        EXPECT_FALSE(s.columns().empty()) << type;
      }) << type;
      ++structs;
    }
  }
  EXPECT_GT(structs, 20);
}

}  // namespace
}  // namespace coop::mcap
