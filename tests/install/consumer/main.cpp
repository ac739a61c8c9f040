// A separate project linking the installed tdvio: exercises a header and the library.
#include <cmath>
#include <iostream>

#include <tdvio/math/so3.h>

int main() {
  const Eigen::Vector3d w(0.1, -0.2, 0.3);
  const Eigen::Vector3d back = tdvio::so3::Log(tdvio::so3::Exp(w));
  if ((back - w).norm() > 1e-12) {
    std::cerr << "so3 round trip failed\n";
    return 1;
  }
  std::cout << "tdvio consumer ok\n";
  return 0;
}
