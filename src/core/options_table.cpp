#include "tdvio/core/options_table.h"

#include <sstream>

namespace tdvio {

std::string OptionRange::Describe() const {
  std::ostringstream os;
  const bool lo_inf = std::isinf(lo), hi_inf = std::isinf(hi);
  if (lo_inf && hi_inf) {
    os << "finite";
  } else if (hi_inf) {
    os << "finite and " << (lo_open ? "> " : ">= ") << lo;
  } else if (lo_inf) {
    os << "finite and " << (hi_open ? "< " : "<= ") << hi;
  } else {
    os << "in " << (lo_open ? "(" : "[") << lo << ", " << hi << (hi_open ? ")" : "]");
  }
  return os.str();
}

}  // namespace tdvio
