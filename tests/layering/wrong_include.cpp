// A deliberately wrong include, checked as if it were a file of src/state/ (layer 1): the
// layering check must reject it (test layering_rejects_upward_include).
#include "filter/estimator_mode.h"
