#pragma once
/// @file SensorNoise.h
/// @brief The Kinect-like depth noise model of the synthetic sample, after Nguyen, Izadi & Lovell,
/// "Modeling Kinect Sensor Noise for Improved 3D Reconstruction and Tracking", 3DIMPVT 2012:
/// - axial noise N(0, sigma(z)) along the optical axis, sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 m
///   (their fit for incidence angles up to ~60 deg; the growth towards 90 deg is replaced by the
///   grazing-angle dropout below);
/// - no depth where the ray meets the surface at more than 80 deg from its normal;
/// - dropout at depth discontinuities: the structured-light matcher fails on windows that mix
///   foreground and background, so a pixel next to a jump of more than 5 % of its depth (or next
///   to no surface at all) is lost with probability 1/2;
/// - depth quantised to 1 mm (the PNG's unit) and limited to the 0.3-5 m working range.
/// Colour stays exact: it is ground truth for colour fusion, and sensor colour noise would only
/// average out.

#include <opencv2/core.hpp>

#include <random>

namespace vdbpaint::sample {

/// Axial depth noise standard deviation (metres) at depth @a z (metres).
double kinectAxialSigma(double z);

/// Turns @a depth (CV_32FC1 metres, 0 = no surface; a copy of @a cleanDepth) into sensor
/// measurements, 0 = invalid. @a incidenceCos (CV_32FC1) holds, per pixel, the |cosine| of the
/// angle between the ray and the surface normal. Draws from @a rng in pixel order, so the result
/// depends only on the generator's state.
void applySensorNoise(cv::Mat& depth, const cv::Mat& cleanDepth, const cv::Mat& incidenceCos, std::mt19937_64& rng);

} // namespace vdbpaint::sample
