#pragma once
/// \file quadrature.hpp
/// The one quadrature rule of the project: 5-point Gauss-Legendre on [0, 1] (exact to
/// degree 9). The truth forms a period-mean accelerometer sample with it, and the filter's
/// period-mean measurement model integrates its own prediction over the same nodes.
#include <array>

namespace platalign {

inline constexpr std::array<double, 5> kGauss5Nodes = {
    0.5 - 0.45308992296933199640, 0.5 - 0.26923465505284154552, 0.5, 0.5 + 0.26923465505284154552,
    0.5 + 0.45308992296933199640};
inline constexpr std::array<double, 5> kGauss5Weights = {
    0.11846344252809454376, 0.23931433524968323402, 0.28444444444444444444, 0.23931433524968323402,
    0.11846344252809454376};

}  // namespace platalign
