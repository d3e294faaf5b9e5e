#pragma once
/// \file
/// \brief Umbrella header: includes the whole public API of bedload.

#include <bedload/core/constants.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/types.hpp>
#include <bedload/version.hpp>
