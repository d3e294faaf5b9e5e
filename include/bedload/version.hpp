#pragma once
/// \file
/// \brief Library version.

namespace bedload {

/// \brief Major version of the library.
inline constexpr int version_major = 0;
/// \brief Minor version of the library.
inline constexpr int version_minor = 1;
/// \brief Patch version of the library.
inline constexpr int version_patch = 0;
/// \brief The version as text.
inline constexpr const char* version_string = "0.1.0";

}  // namespace bedload
