#include "tdvio/core/options_table.h"

#include <sstream>

namespace tdvio {

std::string OptionRange::Describe(bool integer) const {
  std::ostringstream os;
  const bool lo_inf = std::isinf(lo), hi_inf = std::isinf(hi);
  const char* finite_and = integer ? "" : "finite and ";
  if (lo_inf && hi_inf) {
    os << (integer ? "an integer" : "finite");
  } else if (hi_inf) {
    os << finite_and << (lo_open ? "> " : ">= ") << lo;
  } else if (lo_inf) {
    os << finite_and << (hi_open ? "< " : "<= ") << hi;
  } else {
    os << "in " << (lo_open ? "(" : "[") << lo << ", " << hi << (hi_open ? ")" : "]");
  }
  return os.str();
}

}  // namespace tdvio
