#include "coop/runtime/options.hpp"

#include <gtest/gtest.h>

namespace coop::runtime {
namespace {

struct Parsed {
  std::string name = "default";
  int domain = 0;
  unsigned count = 3;
  double rate = 10.0;
  bool flag = false;
};

OptionParser make_parser(Parsed& p) {
  OptionParser parser("prog", "summary");
  parser.add("name", "a name", &p.name);
  parser.add("domain", "a domain", &p.domain);
  parser.add("count", "a count", &p.count);
  parser.add("rate", "a rate", &p.rate);
  parser.add_flag("flag", "a flag", &p.flag);
  return parser;
}

TEST(OptionParser, ParsesSeparateAndEqualsForms) {
  Parsed p;
  OptionParser parser = make_parser(p);
  const char* argv[] = {"prog", "--name", "ugv_3", "--domain=7", "--rate", "2.5", "--flag", "pos"};
  ASSERT_TRUE(parser.parse(8, argv));
  EXPECT_EQ(p.name, "ugv_3");
  EXPECT_EQ(p.domain, 7);
  EXPECT_DOUBLE_EQ(p.rate, 2.5);
  EXPECT_TRUE(p.flag);
  EXPECT_EQ(parser.positional(), std::vector<std::string>{"pos"});
}

TEST(OptionParser, DefaultsSurviveWhenAbsent) {
  Parsed p;
  OptionParser parser = make_parser(p);
  const char* argv[] = {"prog"};
  ASSERT_TRUE(parser.parse(1, argv));
  EXPECT_EQ(p.name, "default");
  EXPECT_EQ(p.count, 3u);
}

TEST(OptionParser, HelpReturnsFalseAndUsageListsOptionsWithDefaults) {
  Parsed p;
  OptionParser parser = make_parser(p);
  const char* argv[] = {"prog", "--help"};
  EXPECT_FALSE(parser.parse(2, argv));
  const std::string usage = parser.usage();
  EXPECT_NE(usage.find("--rate VALUE"), std::string::npos);
  EXPECT_NE(usage.find("(default: 10)"), std::string::npos);
  EXPECT_NE(usage.find("--flag\n"), std::string::npos);
}

TEST(OptionParser, UnknownOptionNamed) {
  Parsed p;
  OptionParser parser = make_parser(p);
  const char* argv[] = {"prog", "--nope"};
  EXPECT_THROW(
      {
        try {
          parser.parse(2, argv);
        } catch (const OptionError& e) {
          EXPECT_NE(std::string(e.what()).find("--nope"), std::string::npos);
          throw;
        }
      },
      OptionError);
}

TEST(OptionParser, RejectsNonNumbersNaNAndOutOfRange) {
  for (const char* bad : {"abc", "1.5x", "nan", "inf", ""}) {
    Parsed p;
    OptionParser parser = make_parser(p);
    const char* argv[] = {"prog", "--rate", bad};
    EXPECT_THROW(parser.parse(3, argv), OptionError) << bad;
    EXPECT_DOUBLE_EQ(p.rate, 10.0) << "value changed despite the error";
  }
  Parsed p;
  OptionParser parser = make_parser(p);
  const char* negative[] = {"prog", "--count", "-1"};
  EXPECT_THROW(parser.parse(3, negative), OptionError);
  const char* fractional[] = {"prog", "--domain", "1.5"};
  EXPECT_THROW(parser.parse(3, fractional), OptionError);
}

TEST(OptionParser, MissingValueAndValueOnFlagRejected) {
  Parsed p;
  OptionParser parser = make_parser(p);
  const char* missing[] = {"prog", "--rate"};
  EXPECT_THROW(parser.parse(2, missing), OptionError);
  const char* flag_value[] = {"prog", "--flag=yes"};
  EXPECT_THROW(parser.parse(2, flag_value), OptionError);
}

TEST(OptionParser, DuplicateRegistrationIsAProgrammingError) {
  std::string a;
  OptionParser parser("prog");
  parser.add("x", "", &a);
  EXPECT_THROW(parser.add("x", "", &a), std::logic_error);
}

TEST(ParseIdList, ReadsIdsWithBlanksAndNothingFromAnEmptyText) {
  EXPECT_EQ(parse_id_list("1,2, 4 ", "--ugv-ids"), (std::vector<std::uint32_t>{1, 2, 4}));
  EXPECT_TRUE(parse_id_list("", "--ugv-ids").empty());
  EXPECT_EQ(parse_id_list("4294967295", "--ugv-ids"), (std::vector<std::uint32_t>{4294967295u}));
}

TEST(ParseIdList, NamesTheOptionAndTheItemThatIsNotAnId) {
  for (const char* bad : {"1,x", "1,,2", "-1", "+3", "2.5", "4294967296", "99999999999999999999"}) {
    try {
      parse_id_list(bad, "--ugv-ids");
      ADD_FAILURE() << bad << " was taken";
    } catch (const OptionError& e) {
      EXPECT_NE(std::string(e.what()).find("--ugv-ids: '"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("is not a robot id"), std::string::npos) << e.what();
    }
  }
}

TEST(OptionParser, ParseOrExitGivesTheCommandsExitCodeAndItsOneLine) {
  int rate = 0;
  OptionParser p("tool ARG");
  p.add("rate", "a rate", &rate);
  const char* good[] = {"tool", "--rate", "5", "x"};
  EXPECT_EQ(p.parse_or_exit(4, good, "coopctl tool"), std::nullopt);
  EXPECT_EQ(rate, 5);

  const char* bad[] = {"tool", "--bogus"};
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(p.parse_or_exit(2, bad, "coopctl tool"), std::optional<int>(2));
  EXPECT_EQ(::testing::internal::GetCapturedStderr(),
            "coopctl tool: error: unknown option --bogus (see --help)\n");

  const char* help[] = {"tool", "--help"};
  ::testing::internal::CaptureStdout();
  EXPECT_EQ(p.parse_or_exit(2, help, "coopctl tool"), std::optional<int>(0));
  EXPECT_NE(::testing::internal::GetCapturedStdout().find("usage: tool ARG"), std::string::npos);
}

}  // namespace
}  // namespace coop::runtime
