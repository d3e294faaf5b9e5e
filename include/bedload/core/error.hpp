#pragma once
/// \file
/// \brief The library's exception types and the parameter checks every component uses.

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace bedload {

/// \brief Base of every exception the library throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// \brief A parameter outside its allowed range. The message names the parameter, the value
/// given and the range allowed; the parts are also available separately.
class ParameterError : public Error {
 public:
  /// \brief Build the message "parameter 'NAME' = VALUE is invalid; allowed: RANGE".
  ParameterError(std::string name, std::string value, std::string allowed)
      : Error("bedload: parameter '" + name + "' = " + value + " is invalid; allowed: " + allowed),
        m_name(std::move(name)),
        m_value(std::move(value)),
        m_allowed(std::move(allowed)) {}

  /// \brief The parameter's name as the user spells it.
  [[nodiscard]] const std::string& parameter() const noexcept { return m_name; }
  /// \brief The value given, as text.
  [[nodiscard]] const std::string& value() const noexcept { return m_value; }
  /// \brief The allowed range, as text.
  [[nodiscard]] const std::string& allowed() const noexcept { return m_allowed; }

 private:
  std::string m_name;
  std::string m_value;
  std::string m_allowed;
};

/// \brief A state that cannot be continued from (NaN, a grain lost, a diverging solve).
class StateError : public Error {
 public:
  using Error::Error;
};

namespace detail {

/// \brief Format a number so that the user recognises the value they typed.
inline std::string format_value(double value) {
  std::ostringstream out;
  out << std::setprecision(10) << value;
  return out.str();
}

}  // namespace detail

/// \brief Throw a ParameterError for a numeric parameter.
[[noreturn]] inline void throw_parameter_error(std::string_view name, double value,
                                               std::string_view allowed) {
  throw ParameterError(std::string(name), detail::format_value(value), std::string(allowed));
}

/// \brief Require a finite value strictly greater than zero.
inline void require_positive(std::string_view name, double value) {
  if (!(std::isfinite(value) && value > 0.0)) throw_parameter_error(name, value, "finite and > 0");
}

/// \brief Require a finite value greater than or equal to zero.
inline void require_non_negative(std::string_view name, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    throw_parameter_error(name, value, "finite and >= 0");
  }
}

/// \brief Require a finite value.
inline void require_finite(std::string_view name, double value) {
  if (!std::isfinite(value)) throw_parameter_error(name, value, "a finite number");
}

/// \brief How the ends of an interval are treated by require_in_range().
enum class Bounds { closed, open, left_open, right_open };

/// \brief Require lo <= value <= hi, with each end open or closed as \p bounds says.
inline void require_in_range(std::string_view name, double value, double lo, double hi,
                             Bounds bounds = Bounds::closed) {
  const bool lo_open = bounds == Bounds::open || bounds == Bounds::left_open;
  const bool hi_open = bounds == Bounds::open || bounds == Bounds::right_open;
  const bool ok = std::isfinite(value) && (lo_open ? value > lo : value >= lo) &&
                  (hi_open ? value < hi : value <= hi);
  if (!ok) {
    const std::string range = std::string(lo_open ? "(" : "[") + detail::format_value(lo) + ", " +
                              detail::format_value(hi) + (hi_open ? ")" : "]");
    throw_parameter_error(name, value, range);
  }
}

}  // namespace bedload
