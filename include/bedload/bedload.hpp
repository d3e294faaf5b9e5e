#pragma once
/// \file
/// \brief Umbrella header: includes the whole public API of bedload.

#include <bedload/averaging/sphere_slab.hpp>
#include <bedload/contact/contact_geometry.hpp>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/contact/restitution.hpp>
#include <bedload/core/concepts.hpp>
#include <bedload/core/constants.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/random.hpp>
#include <bedload/core/types.hpp>
#include <bedload/dem/bed_builder.hpp>
#include <bedload/dem/binary_collision.hpp>
#include <bedload/dem/domain.hpp>
#include <bedload/dem/neighbor_list.hpp>
#include <bedload/dem/particle_store.hpp>
#include <bedload/dem/system.hpp>
#include <bedload/version.hpp>
