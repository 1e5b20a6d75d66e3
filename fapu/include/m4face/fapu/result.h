// Forwarding header: Result, Status and Error live in base/ (target m4face::base), which
// m4face::fapu links publicly. New code includes m4face/base/result.h.
#pragma once

#include "m4face/base/result.h"  // IWYU pragma: export
