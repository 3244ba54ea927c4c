// Reference ankle trajectories: the file format and its errors, interpolation, the cycle centre,
// the paper's scaling, and the shipped normative reference.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "display/feedback.hpp"
#include "display/normative_reference.hpp"
#include "display/reference_trajectory.hpp"
#include "sim/gait_pattern.hpp"

namespace exodyad::display {
namespace {

using model::Vec2;
constexpr double kPi = 3.14159265358979323846;

// An ellipse about (cx, cy) with radii (a, b), n uniform samples, as file text.
std::string ellipse_text(int n, double cx = 0.05, double cy = -0.70, double a = 0.30,
                         double b = 0.06) {
  std::string t =
      "# exodyad reference ankle trajectory, format 1\n# source: test ellipse\n"
      "# leg: left\n\nphase,x,y\n";
  for (int i = 0; i < n; ++i) {
    const double p = static_cast<double>(i) / n;
    char row[96];
    std::snprintf(row, sizeof row, "%.17g,%.17g,%.17g\n", p, cx + a * std::cos(2 * kPi * p),
                  cy + b * std::sin(2 * kPi * p));
    t += row;
  }
  return t;
}

std::string error_of(const std::string& text) {
  try {
    ReferenceTrajectory::parse(text, "ref.csv");
  } catch (const ReferenceError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ReferenceFormat, ParsesHeaderMetadataAndRows) {
  const auto r = ReferenceTrajectory::parse(ellipse_text(16), "e.csv");
  ASSERT_EQ(r.samples().size(), 16u);
  EXPECT_EQ(r.source(), "test ellipse");
  ASSERT_TRUE(r.leg().has_value());
  EXPECT_EQ(*r.leg(), model::Leg::Left);
  EXPECT_DOUBLE_EQ(r.samples()[4].phase, 0.25);
  EXPECT_NEAR(r.samples()[4].ankle.x(), 0.05, 1e-15);  // cos(pi / 2) = 0
  EXPECT_NEAR(r.samples()[4].ankle.y(), -0.64, 1e-15);
}

TEST(ReferenceFormat, SpacesCommentsAndPlusSignsAreAccepted) {
  const std::string t =
      "# leg: either\nphase , x , y\r\n0, 0.1, -0.7\n# a comment between rows\n0.125,+0.2,-0.7\n"
      "0.25,0.3,-0.7\n0.375,0.3,-0.75\n0.5,0.2,-0.75\n0.625,0.1,-0.75\n0.75,0.0,-0.75\n"
      "  0.875 ,0.0,-0.72  \n";
  const auto r = ReferenceTrajectory::parse(t, "t.csv");
  EXPECT_EQ(r.samples().size(), 8u);
  EXPECT_FALSE(r.leg().has_value());
  EXPECT_DOUBLE_EQ(r.samples()[1].ankle.x(), 0.2);
  EXPECT_DOUBLE_EQ(r.samples()[7].phase, 0.875);
}

TEST(ReferenceFormat, ErrorsNameFileLineAndReason) {
  const std::string head = "# leg: left\nphase,x,y\n";
  std::string rows;
  for (int i = 0; i < 8; ++i) rows += std::to_string(i / 8.0) + ",0.1,-0.7\n";
  EXPECT_EQ(error_of(rows),
            "ref.csv:1: expected the header row 'phase,x,y' (got '0.000000,0.1,-0.7')");
  EXPECT_EQ(error_of("# only comments\n"), "ref.csv: no header row 'phase,x,y'");
  EXPECT_EQ(error_of(head + "0,0.1\n"),
            "ref.csv:3: expected 3 comma-separated numbers phase,x,y (got '0,0.1')");
  EXPECT_EQ(error_of(head + "0,0.1,-0.7,4\n"), "ref.csv:3: y: not a number ('-0.7,4')");
  EXPECT_EQ(error_of(head + "0,abc,-0.7\n"), "ref.csv:3: x: not a number ('abc')");
  EXPECT_EQ(error_of(head + "0,,-0.7\n"), "ref.csv:3: x: not a number ('')");
  EXPECT_EQ(error_of(head + "0.5,0.1,-0.7\n0.4,0.1,-0.7\n"),
            "ref.csv:4: phase must increase (0.4 after 0.5)");
  EXPECT_EQ(error_of(head + "0.5,0.1,-0.7\n0.5,0.1,-0.7\n"),
            "ref.csv:4: phase must increase (0.5 after 0.5)");
  EXPECT_EQ(error_of(head + "1,0.1,-0.7\n"), "ref.csv:3: phase must be in [0, 1) (got 1)");
  EXPECT_EQ(error_of(head + "-0.1,0.1,-0.7\n"), "ref.csv:3: phase must be in [0, 1) (got -0.1)");
  EXPECT_EQ(error_of(head + "0,0.1,-2.5\n"),
            "ref.csv:3: y must be a finite number within +-2 m (got -2.5)");
  EXPECT_EQ(error_of(head + "0,nan,-0.7\n"),
            "ref.csv:3: x must be a finite number within +-2 m (got nan)");
  EXPECT_EQ(error_of(head + "0,0,0.0001\n"),
            "ref.csv:3: the ankle is at the hip (|(x, y)| < 1 mm)");
  EXPECT_EQ(error_of("# leg: both\nphase,x,y\n"),
            "ref.csv:1: leg must be left, right or either (got 'both')");
  EXPECT_EQ(error_of(head + "0,0.1,-0.7\n0.5,0.1,-0.6\n"),
            "ref.csv: needs at least 8 samples over the cycle (got 2)");
}

TEST(ReferenceFormat, LoadNamesAMissingFile) {
  try {
    ReferenceTrajectory::load("/nonexistent/ref.csv");
    FAIL() << "no error";
  } catch (const ReferenceError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/ref.csv: cannot open the reference trajectory file");
  }
}

TEST(ReferenceFormat, TextRoundTripKeepsTheNumbers) {
  const auto r = ReferenceTrajectory::parse(ellipse_text(40), "e.csv");
  const std::string text = r.to_text({"an extra comment"});
  EXPECT_NE(text.find("# leg: left\n"), std::string::npos);
  EXPECT_NE(text.find("# an extra comment\n"), std::string::npos);
  const auto back = ReferenceTrajectory::parse(text, "back.csv");
  ASSERT_EQ(back.samples().size(), r.samples().size());
  EXPECT_EQ(back.source(), r.source());
  for (std::size_t i = 0; i < r.samples().size(); ++i) {
    EXPECT_NEAR(back.samples()[i].phase, r.samples()[i].phase, 5e-7);
    EXPECT_NEAR((back.samples()[i].ankle - r.samples()[i].ankle).norm(), 0, 1e-7);
  }
}

TEST(ReferenceGeometry, InterpolatesLinearlyAndPeriodically) {
  // x = phase on [0, 7/8], then back to 0 across the cycle's end; y constant.
  std::vector<ReferenceSample> s;
  for (int i = 0; i < 8; ++i) s.push_back({i / 8.0, Vec2(i / 8.0, -0.7)});
  const ReferenceTrajectory r(s, "saw", std::nullopt);
  EXPECT_NEAR(r.at(0.3).x(), 0.3, 1e-15);
  EXPECT_NEAR(r.at(1.3).x(), 0.3, 1e-15);   // periodic
  EXPECT_NEAR(r.at(-0.7).x(), 0.3, 1e-15);  // -0.7 is phase 0.3
  // Half-way through the wrap segment [7/8, 1): between 7/8 and 0.
  EXPECT_NEAR(r.at(15.0 / 16).x(), 7.0 / 16, 1e-15);
  EXPECT_NEAR(r.at(0.875).x(), 0.875, 1e-15);
  // Mean of the piecewise-linear path: integral of x over [0, 7/8] is 49/128, the wrap segment
  // adds its midpoint 7/16 times its span 1/8; 56/128 in all.
  EXPECT_NEAR(r.centre().x(), 56.0 / 128, 1e-15);
  EXPECT_NEAR(r.centre().y(), -0.7, 1e-15);
}

TEST(ReferenceGeometry, CentreOfAUniformEllipseIsItsCentre) {
  // sum_i cos(2 pi i / n) = 0 for n > 1: the trapezoidal mean is the ellipse's centre exactly.
  const auto r = ReferenceTrajectory::parse(ellipse_text(24), "e.csv");
  EXPECT_NEAR(r.centre().x(), 0.05, 1e-14);
  EXPECT_NEAR(r.centre().y(), -0.70, 1e-14);
}

TEST(ReferenceScaling, ScalesTheDisplacementAboutTheCentre) {
  const auto r = ReferenceTrajectory::parse(ellipse_text(24), "e.csv");
  const auto s = r.scaled(Vec2(1.35, 1.20));
  ASSERT_EQ(s.samples().size(), 24u);
  // Sample 0 is (cx + a, cy): 0.05 + 1.35 * 0.30. Sample 6 (phase 1/4) is (cx, cy + 1.2 b).
  EXPECT_NEAR(s.samples()[0].ankle.x(), 0.05 + 1.35 * 0.30, 1e-14);
  EXPECT_NEAR(s.samples()[0].ankle.y(), -0.70, 1e-14);
  EXPECT_NEAR(s.samples()[6].ankle.x(), 0.05, 1e-14);
  EXPECT_NEAR(s.samples()[6].ankle.y(), -0.70 + 1.20 * 0.06, 1e-14);
  EXPECT_NEAR((s.centre() - r.centre()).norm(), 0, 1e-14);
  EXPECT_NE(s.source().find("scaled by x 1.35, y 1.2"), std::string::npos) << s.source();
  EXPECT_EQ(s.leg(), r.leg());
}

TEST(ReferenceScaling, RejectsBadFactors) {
  const auto r = ReferenceTrajectory::parse(ellipse_text(8), "e.csv");
  for (const Vec2& f : {Vec2(0, 1), Vec2(1, -1), Vec2(3.5, 1), Vec2(1, std::nan(""))}) {
    EXPECT_THROW(r.scaled(f), ReferenceError) << f.transpose();
  }
  try {
    r.scaled(Vec2(1, 0));
  } catch (const ReferenceError& e) {
    EXPECT_STREQ(e.what(), "reference scaling: the vertical (y) factor must be in (0, 3] (got 0)");
  }
}

TEST(ReferenceScaling, DisplayReferenceIsTheScaledPathResampled) {
  const auto r = ReferenceTrajectory::parse(ellipse_text(50), "e.csv");
  const auto d = make_display_reference(r, model::Leg::Left, Vec2(1.35, 1.2), 100);
  ASSERT_EQ(d->points.size(), 100u);
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (const Vec2& p : d->points) {
    x0 = std::min(x0, p.x());
    x1 = std::max(x1, p.x());
    y0 = std::min(y0, p.y());
    y1 = std::max(y1, p.y());
  }
  // Every second resampled point is a sample of the 50-gon: the extremes are the ellipse's.
  EXPECT_NEAR(x1 - x0, 2 * 1.35 * 0.30, 1e-12);
  EXPECT_NEAR(y1 - y0, 2 * 1.20 * 0.06 * std::sin(2 * kPi * 12 / 50.0), 1e-12);
  EXPECT_NEAR((d->centre - Vec2(0.05, -0.70)).norm(), 0, 1e-14);
  EXPECT_EQ(d->scale, Vec2(1.35, 1.2));
}

// --- the shipped normative reference -------------------------------------------------------

const std::filesystem::path kShipped =
    std::filesystem::path(EXODYAD_SOURCE_DIR) / "hw/reference/normative-ankle.csv";

TEST(NormativeReference, RegeneratingGivesTheShippedFile) {
  const auto x2 = model::ExoModel::load(std::filesystem::path(EXODYAD_SOURCE_DIR) / "hw/x2.urdf");
  const auto file = ReferenceTrajectory::load(kShipped);
  const auto made = testing::normative_ankle_reference(*x2);
  ASSERT_EQ(file.samples().size(), made.samples().size());
  ASSERT_EQ(file.samples().size(), static_cast<std::size_t>(testing::kNormativeSamples));
  EXPECT_FALSE(file.leg().has_value());
  EXPECT_EQ(file.source(), made.source());
  for (std::size_t i = 0; i < file.samples().size(); ++i) {
    EXPECT_NEAR(file.samples()[i].phase, made.samples()[i].phase, 1e-6) << i;
    EXPECT_NEAR(file.samples()[i].ankle.x(), made.samples()[i].ankle.x(), 1e-6) << i;
    EXPECT_NEAR(file.samples()[i].ankle.y(), made.samples()[i].ankle.y(), 1e-6) << i;
  }
}

TEST(NormativeReference, IsThePlanarLegKinematicsOfTheGaitPattern) {
  // Closed-form two-link leg (thigh = hip - pitch, shank = thigh - knee, angles
  // from the downward vertical, positive forward), independent of the KDL chains.
  const double lt = 0.39, ls = 0.40;  // hw/x2.urdf
  const auto file = ReferenceTrajectory::load(kShipped);
  const auto pattern = sim::GaitPattern::winter(1, 1, 0, 0, testing::kNormativeStanceFraction);
  for (const ReferenceSample& s : file.samples()) {
    sim::LegReference leg;
    pattern.evaluate(s.phase, leg);
    const double thigh = leg.q[0], shank = leg.q[0] - leg.q[1];
    const Vec2 expected(lt * std::sin(thigh) + ls * std::sin(shank),
                        -lt * std::cos(thigh) - ls * std::cos(shank));
    EXPECT_NEAR((s.ankle - expected).norm(), 0, 2e-7) << "phase " << s.phase;
  }
  // Heel strike (Winter: hip 30 deg, knee 3 deg; the 4-harmonic fit is within a few degrees):
  // the ankle well ahead of the hip and almost a leg length below it.
  const Vec2 hs = file.at(0.0);
  const double hip = 30 * kPi / 180, knee = 3 * kPi / 180;
  EXPECT_NEAR(hs.x(), lt * std::sin(hip) + ls * std::sin(hip - knee), 0.03);
  EXPECT_NEAR(hs.y(), -lt * std::cos(hip) - ls * std::cos(hip - knee), 0.03);
}

TEST(NormativeReference, PaperScalingEnlargesStrideAndClearance) {
  const auto file = ReferenceTrajectory::load(kShipped);
  const auto d = make_display_reference(file, model::Leg::Left, Vec2(1.35, 1.20), 100);
  const auto range = [](const std::vector<Vec2>& pts, int k) {
    double lo = 1e9, hi = -1e9;
    for (const Vec2& p : pts) {
      lo = std::min(lo, p[k]);
      hi = std::max(hi, p[k]);
    }
    return hi - lo;
  };
  std::vector<Vec2> original;
  for (const auto& s : file.samples()) original.push_back(s.ankle);
  EXPECT_NEAR(range(d->points, 0), 1.35 * range(original, 0), 1e-12);
  EXPECT_NEAR(range(d->points, 1), 1.20 * range(original, 1), 1e-12);
}

}  // namespace
}  // namespace exodyad::display
