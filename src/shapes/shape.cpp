#include "shapes/shape.h"

#include <Eigen/Eigenvalues>

namespace ss {

Mat3 set_principal_frame(ShapeTemplate& t, const SolidProperties& s, double density,
                         double isotropic_tolerance) {
  t.density = density;
  t.volume = s.volume;
  t.mass = density * s.volume;
  const Mat3 I = density * s.inertia;
  Eigen::SelfAdjointEigenSolver<Mat3> es(I);
  Mat3 R = es.eigenvectors();
  if (R.determinant() < 0) R.col(2) = -R.col(2);  // right-handed body frame
  t.inertia = es.eigenvalues();
  const double mean = t.inertia.mean();
  t.isotropic_tolerance = isotropic_tolerance;
  t.isotropic = (t.inertia.maxCoeff() - t.inertia.minCoeff()) <= isotropic_tolerance * mean;
  if (t.isotropic) t.inertia.setConstant(mean);
  return R;
}

}  // namespace ss
