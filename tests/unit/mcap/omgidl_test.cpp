// Self-contained omgidl schema text from IDL files that include each other.
#include "coop/mcap/omgidl.hpp"

#include <gtest/gtest.h>

#include "coop/mcap/records.hpp"

namespace coop::mcap {
namespace {

const std::map<std::string, std::string> kFiles = {
    {"common.idl", "module coop { struct Header { double t; }; };\n"},
    {"geo.idl", "#include \"common.idl\"\nmodule coop { struct P { Header h; }; };\n"},
    {"sensors.idl",
     "// sensors\n#include \"common.idl\"\n#include <idl/geo.idl>\n"
     "module coop { struct Imu { Header h; P p; }; };\n"},
};

TEST(OmgIdlSchema, InlinesEveryIncludedFileOnceBeforeItsUser) {
  const std::string text = omgidl_schema("sensors.idl", kFiles);
  const auto common = text.find("struct Header");
  const auto geo = text.find("struct P ");
  const auto imu = text.find("struct Imu");
  ASSERT_NE(common, std::string::npos) << text;
  ASSERT_NE(geo, std::string::npos) << text;
  ASSERT_NE(imu, std::string::npos) << text;
  EXPECT_LT(common, geo);
  EXPECT_LT(geo, imu);
  EXPECT_EQ(text.find("struct Header", common + 1), std::string::npos) << "inlined twice";
  EXPECT_EQ(text.find("\n#include"), std::string::npos) << "include directive left: " << text;
  EXPECT_NE(text.find("// #include \"common.idl\""), std::string::npos);
}

TEST(OmgIdlSchema, FileWithoutIncludesIsUnchangedApartFromItsBanner) {
  EXPECT_EQ(omgidl_schema("common.idl", kFiles),
            "// ---- common.idl ----\n" + kFiles.at("common.idl"));
}

TEST(OmgIdlSchema, MissingIncludeNamesBothFiles) {
  auto files = kFiles;
  files.erase("common.idl");
  try {
    omgidl_schema("geo.idl", files);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'common.idl' (included by geo.idl)"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace coop::mcap
