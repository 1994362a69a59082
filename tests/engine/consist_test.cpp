#include "engine/consist.h"

#include <gtest/gtest.h>

#include <chrono>

namespace ltd::engine {
namespace {

const Catalogue& cat() { return Catalogue::builtin(); }

TEST(Formation, TwentyThousandTonneOnePlusOne) {
  Consist c = parse_formation("HXD1 + C80×105 + HXD1 + C80×105 + EOT", cat());
  ASSERT_EQ(c.vehicles.size(), 212u);
  EXPECT_EQ(c.loco_groups, 2);
  EXPECT_EQ(c.vehicles[0].loco_group, 0);
  EXPECT_EQ(c.vehicles[106].loco_group, 1);
  EXPECT_EQ(c.vehicles[1].loco_group, -1);
  EXPECT_TRUE(c.end_of_train_device);
  // 2 x 200 t + 210 x 100 t + 20 kg EOT on the last wagon.
  EXPECT_NEAR(c.total_mass_kg(), 21400e3 + 20.0, 1e-6);
  EXPECT_NEAR(c.total_length_m(), 2 * 35.222 + 210 * 12.0, 1e-9);
  EXPECT_NEAR(c.vehicles.back().mass_kg, 100e3 + 20.0, 1e-9);
}

TEST(Formation, ThirtyThousandTonneWithGroupsAndUnits) {
  FormationOptions o;
  o.unit_size = 3;
  Consist c =
      parse_formation("2*HXD1 + 105*C80B + 2*HXD1 + 105*C80B + 2*HXD1 + 105*C80B + SS4G", cat(), o);
  ASSERT_EQ(c.vehicles.size(), 322u);
  EXPECT_EQ(c.loco_groups, 4);
  EXPECT_EQ(c.vehicles[0].loco_group, 0);
  EXPECT_EQ(c.vehicles[1].loco_group, 0);
  EXPECT_EQ(c.vehicles[107].loco_group, 1);
  EXPECT_EQ(c.vehicles[108].loco_group, 1);
  EXPECT_EQ(c.vehicles.back().loco_group, 3);
  // Wagons 2,3,4 form the first unit: drawbars 2->3, 3->4, coupler 4->5.
  EXPECT_TRUE(c.vehicles[2].drawbar_to_next);
  EXPECT_TRUE(c.vehicles[3].drawbar_to_next);
  EXPECT_FALSE(c.vehicles[4].drawbar_to_next);
  EXPECT_FALSE(c.vehicles[1].drawbar_to_next);    // locomotive
  EXPECT_FALSE(c.vehicles[106].drawbar_to_next);  // last wagon before a locomotive
}

TEST(Formation, SignsAndSpaces) {
  for (const char* f :
       {"HXD1+C80x3", "HXD1 + 3 X C80", "HXD1+3×C80", "HXD1 + C80 * 3", "1*HXD1+C80X3"}) {
    Consist c = parse_formation(f, cat());
    ASSERT_EQ(c.vehicles.size(), 4u) << f;
    EXPECT_EQ(c.vehicles[3].type->id, "C80") << f;
  }
}

TEST(Formation, ErrorsNameTheTerm) {
  try {
    parse_formation("HXD1 + C81×105", cat());
    FAIL();
  } catch (const FormationError& e) {
    EXPECT_NE(std::string(e.what()).find("C81"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_formation("HXD1 + ", cat()), FormationError);
  EXPECT_THROW(parse_formation("HXD1 + 0*C80", cat()), FormationError);
  EXPECT_THROW(parse_formation("2*HXD1*3", cat()), FormationError);
  EXPECT_THROW(parse_formation("EOT + C80", cat()), FormationError);
}

// Whole-train limits: a formation of twelve 99999-wagon terms (1.2 M wagons)
// is refused at its first term, before a vehicle is built, and quickly; the
// largest real trains still parse.
TEST(Formation, WholeTrainLimits) {
  std::string hostile = "HXD1";
  for (int i = 0; i < 12; ++i) hostile += " + 99999*C80";
  const auto t0 = std::chrono::steady_clock::now();
  try {
    parse_formation(hostile, cat());
    FAIL() << "accepted " << hostile;
  } catch (const FormationError& e) {
    EXPECT_NE(std::string(e.what()).find("100000 vehicles, over the limit of 2000"),
              std::string::npos)
        << e.what();
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);
  // Mass: 1,900 loaded C80 = 190,000 t + locomotives is within; 2,000 vehicles of
  // 100 t plus locomotives exceeds 200,000 t before the vehicle count does.
  EXPECT_NO_THROW(parse_formation("HXD1 + 1900*C80", cat()));
  try {
    parse_formation("4*HXD1 + 1996*C80", cat());
    FAIL();
  } catch (const FormationError& e) {
    EXPECT_NE(std::string(e.what()).find("over the limit of 200000 t"), std::string::npos)
        << e.what();
  }
  // The 30,000 t "1+1+1+1" of ltd-model.md is far inside.
  EXPECT_NO_THROW(parse_formation(
      "2*HXD1 + 105*C80B + 2*HXD1 + 105*C80B + 2*HXD1 + 105*C80B + SS4G", cat()));
}

TEST(EquivalentConsist, WholeTrainLimits) {
  HeaderFacts f;
  f.cars = 100;
  f.gross_t = 1e29;  // a 总重 no train has
  try {
    equivalent_consist(f, cat());
    FAIL();
  } catch (const FormationError& e) {
    EXPECT_NE(std::string(e.what()).find("over the limit of 200000 t"), std::string::npos)
        << e.what();
  }
  f.gross_t = 10000.0;
  f.cars = 1'000'000;
  EXPECT_THROW(equivalent_consist(f, cat()), FormationError);
  f.cars = 100;
  f.length_units = 1e9;  // 11,000,000 km of 计长
  EXPECT_THROW(equivalent_consist(f, cat()), FormationError);
  f.length_units = 120.0;
  EXPECT_EQ(equivalent_consist(f, cat()).vehicles.size(), 101u);
}

TEST(Formation, CentreOffsets) {
  Consist c = parse_formation("HXD1 + 2*C80", cat());
  auto x = c.centre_offsets_m();
  ASSERT_EQ(x.size(), 3u);
  EXPECT_DOUBLE_EQ(x[0], 17.611);
  EXPECT_DOUBLE_EQ(x[1], 35.222 + 6.0);
  EXPECT_DOUBLE_EQ(x[2], 35.222 + 18.0);
}

TEST(EquivalentConsist, FromHeaderFacts) {
  HeaderFacts h{21000.0, 210, 231.0, 16800.0, ""};
  Consist c = equivalent_consist(h, cat());
  ASSERT_EQ(c.vehicles.size(), 212u);
  EXPECT_EQ(c.loco_groups, 2);
  EXPECT_EQ(c.vehicles[0].type->id, "HXD1");
  EXPECT_EQ(c.vehicles[106].type->id, "HXD1");  // after 105 wagons
  EXPECT_NEAR(c.total_mass_kg(), 21000e3 + 400e3, 1e-6);
  EXPECT_NEAR(c.vehicles[1].length_m, 231.0 * 11.0 / 210, 1e-12);
  Consist small = equivalent_consist({5000.0, 60, 0.0, 0.0, "SS4G"}, cat());
  EXPECT_EQ(small.loco_groups, 1);
  EXPECT_EQ(small.vehicles.size(), 61u);
  EXPECT_THROW(equivalent_consist({1000.0, 10, 0, 0, "XYZ"}, cat()), FormationError);
}

}  // namespace
}  // namespace ltd::engine
