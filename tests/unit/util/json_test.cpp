// JSON through nlohmann: numbers in their shortest form that reads back exactly, non-finite numbers
// as null, strings escaped, key order kept; a file that does not parse is named with its line.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "util/errors.hpp"
#include "util/json.hpp"
#include "util/json_read.hpp"

namespace {

std::string compact(demlab::JsonWriter& w) { return w.pretty(false).str(); }

TEST(JsonWriter, NumbersPrintInTheirShortestExactForm) {
  demlab::JsonWriter w;
  w.begin_object().field("load_kPa", 50.031).field("sum", 0.1 + 0.2).field("small", 1.2e-5).field("n", 27746).end_object();
  EXPECT_EQ(compact(w), R"({"load_kPa":50.031,"sum":0.30000000000000004,"small":1.2e-05,"n":27746})");
  // and each reads back to the same double
  const demlab::JsonValue j = demlab::parse_json(w.str(), "w.json");
  EXPECT_EQ(j.number_or("load_kPa", 0), 50.031);
  EXPECT_EQ(j.number_or("sum", 0), 0.1 + 0.2);
  EXPECT_EQ(j.number_or("small", 0), 1.2e-5);
}

TEST(JsonWriter, NonFiniteIsNullStringsAreEscapedAndKeyOrderIsKept) {
  demlab::JsonWriter w;
  w.begin_object().field("z", std::numeric_limits<double>::quiet_NaN()).field("a", "say \"hi\"\n\t\\");
  w.key("list").begin_array().value(1).value(true).null().begin_object().end_object().end_array();
  w.field("inf", std::numeric_limits<double>::infinity()).end_object();
  EXPECT_EQ(compact(w), R"({"z":null,"a":"say \"hi\"\n\t\\","list":[1,true,null,{}],"inf":null})");
}

TEST(JsonWriter, PrettyIndentsByTwo) {
  demlab::JsonWriter w;
  w.begin_object().field("a", 1).key("b").begin_array().value(2.5).end_array().end_object();
  EXPECT_EQ(w.str(), "{\n  \"a\": 1,\n  \"b\": [\n    2.5\n  ]\n}");
}

TEST(JsonRead, ADocumentThatDoesNotParseIsNamedWithItsLine) {
  auto error_of = [](const std::string& text, const std::string& where) {
    try {
      demlab::parse_json(text, where);
    } catch (const demlab::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error_of("{\n\"a\": 1,\n\"b\" 2}", "f.json").rfind("f.json:3: invalid JSON: ", 0), 0u);
  EXPECT_NE(error_of("[1, 2] x", "g.json").find("after the JSON value"), std::string::npos);
  EXPECT_EQ(error_of("{\"a\": [1, 2]}", "ok.json"), "");
}

}  // namespace
