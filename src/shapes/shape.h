// What a particle *is*: the immutable template shared by all particles of one kind.
//
// Every representation (clump, sphere, and later potential particles and level sets) is built
// from one or more collision *elements*. The solver pairs elements, never representations: a clump
// is a body with several sphere elements, a sphere representation a body with one. A new
// representation adds an element kind (or reuses one), its kernels in src/contact/pairs and one
// registration; the solver does not change.
#pragma once

#include "core/types.h"

#include <cstdint>
#include <memory>
#include <string>
#include <stdexcept>
#include <type_traits>
#include <typeinfo>
#include <vector>

namespace ss {

/// Kind of collision element: a row and column of the pair table. The sphere element is shared
/// by several representations (clump members, the sphere) and is declared here; every other kind
/// is declared by its representation's own geometry header (e.g. kElemPotential in
/// shapes/potential/potential_geometry.h), with the next free value. The pair table refuses two
/// kinds registered with one value (src/contact/register_all.cpp).
using ElemKind = std::uint8_t;
inline constexpr ElemKind kElemSphere = 0;
inline constexpr int kMaxElemKinds = 8;  ///< table size

/// Kinds of wall (analytic, kinematic). The element-wall table is indexed by these.
enum WallKind : std::uint8_t {
  kWallPanel = 0,     ///< finite rectangle
  kWallDisk = 1,      ///< finite circular plate
  kWallCylinder = 2,  ///< lateral surface of a finite cylinder (contact from inside or outside)
  kWallMesh = 3,      ///< triangle mesh from a file (contact/mesh_wall.h)
  kNumWallKinds = 4,
};

/// One collision element of a template, in the body (principal) frame.
struct ElementDef {
  ElemKind kind = kElemSphere;
  Vec3 local = Vec3::Zero();  ///< centre in the body frame
  double radius = 0;          ///< sphere radius / bounding radius of the element
};

/// Immutable shape template: geometry, mass properties and what the kernels need.
/// A template's representation-specific geometry, stored with its type: `as<T>()` returns it
/// only as the type it was stored as and throws std::logic_error otherwise (a kernel registered
/// for the wrong element kind fails at its first access instead of reading foreign memory). The
/// check is one pointer comparison.
class TemplateGeometry {
 public:
  TemplateGeometry() = default;
  template <class T>
  TemplateGeometry(std::shared_ptr<T> p) : ptr_(std::move(p)), tag_(tag<std::remove_const_t<T>>()) {}  // NOLINT
  template <class T>
  const T& as() const {
    if (tag_ != tag<T>() || !ptr_)
      throw std::logic_error(std::string("template geometry read as the wrong type (") + typeid(T).name() + ")");
    return *static_cast<const T*>(ptr_.get());
  }
  template <class T>
  bool holds() const { return ptr_ && tag_ == tag<T>(); }
  explicit operator bool() const { return static_cast<bool>(ptr_); }

 private:
  template <class T>
  static const void* tag() {
    static const char id = 0;
    return &id;
  }
  std::shared_ptr<const void> ptr_;
  const void* tag_ = nullptr;
};

struct ShapeTemplate {
  std::string representation;  ///< "clump", "sphere", ...
  double density = 0;          ///< kg/m^3
  double volume = 0;           ///< m^3, of the true solid (union for clumps)
  double mass = 0;             ///< kg
  Vec3 inertia = Vec3::Zero(); ///< principal moments, kg m^2
  bool isotropic = false;      ///< principal moments equal within isotropic_tolerance
  double isotropic_tolerance = 0;  ///< relative spread of the moments accepted as isotropic
  std::vector<ElementDef> elements;   ///< collision elements, body frame
  std::vector<Vec3> reference_points; ///< TC105 reference sphere centres, body frame (AOR, export)
  double reference_radius = 0;        ///< radius of the reference spheres (the AOR's "top" reading)
  double bound_radius = 0;     ///< radius of a sphere about the centre of mass enclosing the body
  double lever_arm = 0;        ///< largest distance from the centre of mass to a contact point
  double mass_rel_tolerance = 0;  ///< stated relative error of the mass properties
  std::string mass_method;     ///< how mass properties were obtained
  /// Volume of the study's reference particle (TC105: the union of the four spheres, i.e. the
  /// clump), when the representation differs from it; 0 when not recorded.
  double reference_volume = 0;
  /// Representation-specific geometry read by the kernels of its element kind (e.g. the planes
  /// of a potential particle, the grid of a level set); shared by all bodies of the template,
  /// typed: read back only as the type it was stored as (TemplateGeometry::as).
  TemplateGeometry geometry;
  /// One line on the representation's own parameters, for `info` (optional).
  std::string details;
  /// Effective mass at the largest lever arm, 1 / (1/m + L^2 / I_min) (time-step estimate).
  double effective_mass() const {
    const double imin = inertia.minCoeff();
    return 1.0 / (1.0 / mass + lever_arm * lever_arm / imin);
  }
};

/// Mass properties of a general solid given in some input frame.
struct SolidProperties {
  double volume = 0;
  Vec3 centroid = Vec3::Zero();
  Mat3 inertia = Mat3::Zero();  ///< about the centroid, input axes
};

/// Fills mass, principal inertia and the body frame of `t` from solid properties; returns the
/// rotation R (body -> input frame) so that input point p maps to body point R^T (p - centroid).
Mat3 set_principal_frame(ShapeTemplate& t, const SolidProperties& s, double density,
                         double isotropic_tolerance);

}  // namespace ss
