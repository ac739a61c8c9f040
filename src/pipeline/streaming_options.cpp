#include "tdvio/pipeline/streaming_estimator.h"

#include "core/option_check.h"

namespace tdvio {

std::string StreamingOptions::validate() const { return CheckOptions(*this); }

}  // namespace tdvio
