// The tone-mapping operator of io/tone_map.h against values computed here from its documented
// formulas: the fitted ACES curve, the sRGB encoding, the exposure in stops, alpha and bad values.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "io/tone_map.h"

namespace envmap::io {
namespace {

double aces_reference(double x) { return std::clamp(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0); }
double srgb_oetf(double l) { return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055; }
int srgb_reference(double l) { return static_cast<int>(std::lround(255.0 * srgb_oetf(std::clamp(l, 0.0, 1.0)))); }

TEST(ToneMap, AcesFittedMatchesItsFormulaAndSaturates) {
  EXPECT_FLOAT_EQ(aces_fitted(1.0f), 2.54f / 3.16f);  // 0.8038
  EXPECT_NEAR(aces_fitted(0.18f), 0.266899, 1e-5);    // mid-grey
  for (float x : {0.001f, 0.01f, 0.1f, 0.5f, 2.0f, 4.0f, 7.0f})
    EXPECT_NEAR(aces_fitted(x), aces_reference(x), 1e-6) << x;
  EXPECT_EQ(aces_fitted(0.0f), 0.0f);
  EXPECT_EQ(aces_fitted(7.25f), 1.0f);  // the curve passes 1 at 7.24
  EXPECT_EQ(aces_fitted(1e30f), 1.0f);
  EXPECT_EQ(aces_fitted(std::numeric_limits<float>::infinity()), 1.0f);
  EXPECT_EQ(aces_fitted(-3.0f), 0.0f);
  EXPECT_EQ(aces_fitted(std::numeric_limits<float>::quiet_NaN()), 0.0f);
  // Monotonic over the range that matters.
  float last = 0.0f;
  for (float x = 0.0f; x < 10.0f; x += 0.01f) {
    EXPECT_GE(aces_fitted(x), last) << x;
    last = aces_fitted(x);
  }
}

TEST(ToneMap, SrgbEncodingIsTheRoundedTransferFunction) {
  EXPECT_EQ(encode_srgb8(0.0f), 0);
  EXPECT_EQ(encode_srgb8(1.0f), 255);
  EXPECT_EQ(encode_srgb8(2.0f), 255);
  EXPECT_EQ(encode_srgb8(0.5f), 188);        // 255 * 0.7354 = 187.5
  EXPECT_EQ(encode_srgb8(0.2158605f), 128);  // sRGB 128/255
  EXPECT_EQ(encode_srgb8(-1.0f), 0);
  EXPECT_EQ(encode_srgb8(std::numeric_limits<float>::quiet_NaN()), 0);
  // Every value of a dense sweep, except within a hair of a code boundary, gets the direct formula's code.
  int compared = 0;
  for (int i = 0; i <= 200000; ++i) {
    const float l = static_cast<float>(i) / 200000.0f;
    const double exact = 255.0 * srgb_oetf(l);
    if (std::abs(exact - std::floor(exact) - 0.5) < 1e-4) continue;
    ASSERT_EQ(encode_srgb8(l), srgb_reference(l)) << l;
    ++compared;
  }
  EXPECT_GT(compared, 199000);
}

TEST(ToneMap, ExposureIsInStops) {
  // +1 stop doubles the value, -2 quarters it.
  for (float v : {0.01f, 0.3f, 1.0f, 3.0f}) {
    EXPECT_EQ(tone_map_channel(v, std::exp2(1.0f)), tone_map_channel(2.0f * v, 1.0f)) << v;
    EXPECT_EQ(tone_map_channel(v, std::exp2(-2.0f)), tone_map_channel(v / 4.0f, 1.0f)) << v;
  }
  // A linear 1.0 at exposure 0: ACES 0.8038, sRGB 231.6, code 232.
  EXPECT_EQ(tone_map_channel(1.0f, 1.0f), srgb_reference(2.54 / 3.16));
  EXPECT_EQ(tone_map_channel(1.0f, 1.0f), 232);
  // A sun a thousand times the sky is white; at -10 stops it is about 1.0 again.
  EXPECT_EQ(tone_map_channel(1000.0f, 1.0f), 255);
  EXPECT_EQ(tone_map_channel(1024.0f, std::exp2(-10.0f)), 232);
}

TEST(ToneMap, RowsToneMapColourAndClampAlpha) {
  const float in[] = {1.0f,
                      0.0f,
                      1000.0f,
                      1.0f,  // alpha 1
                      0.25f,
                      0.5f,
                      0.125f,
                      0.5f,  // alpha 0.5
                      -1.0f,
                      std::numeric_limits<float>::quiet_NaN(),
                      std::numeric_limits<float>::infinity(),
                      7.0f};
  uint8_t out[12] = {};
  tone_map_row(in, 3, ToneMapping{.exposure_stops = 1.0f}, out);
  EXPECT_EQ(out[0], tone_map_channel(2.0f, 1.0f));
  EXPECT_EQ(out[1], 0);
  EXPECT_EQ(out[2], 255);
  EXPECT_EQ(out[3], 255);
  EXPECT_EQ(out[4], tone_map_channel(0.5f, 1.0f));
  EXPECT_EQ(out[5], tone_map_channel(1.0f, 1.0f));
  EXPECT_EQ(out[6], tone_map_channel(0.25f, 1.0f));
  EXPECT_EQ(out[7], 128);  // alpha is linear and not exposed
  EXPECT_EQ(out[8], 0);
  EXPECT_EQ(out[9], 0);
  EXPECT_EQ(out[10], 255);
  EXPECT_EQ(out[11], 255);
}

TEST(ToneMap, ExposureRangeIsChecked) {
  EXPECT_TRUE(check_exposure(0.0f, "x").ok());
  EXPECT_TRUE(check_exposure(kMinExposureStops, "x").ok());
  EXPECT_TRUE(check_exposure(kMaxExposureStops, "x").ok());
  const Status high = check_exposure(16.5f, "--env-exposure");
  ASSERT_FALSE(high.ok());
  EXPECT_EQ(high.error().message, "--env-exposure: exposure 16.5 stops is outside [-16, 16]");
  EXPECT_FALSE(check_exposure(std::numeric_limits<float>::quiet_NaN(), "x").ok());
  EXPECT_FALSE(check_exposure(-17.0f, "x").ok());
}

}  // namespace
}  // namespace envmap::io
