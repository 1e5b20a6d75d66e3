// Fuzz target: the control-point override items of a face file (JSON), applied to the
// procedural head's design, then checked by the region planner. Must never crash.
#include <cstdint>
#include <string>

#include "design_internal.h"
#include "m4face/face/procedural_head.h"
#include "region_plan.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace m4face;
  static const face::FaceModel head = face::make_procedural_head();
  static const deform::ControlPointDesign base = [] {
    auto d = deform::design_control_points(head);
    return d.ok() ? d.value() : deform::ControlPointDesign{};
  }();
  const std::string text(reinterpret_cast<const char*>(data), size);
  deform::ControlPointDesign design = base;
  if (deform::apply_control_point_overrides(text, head, design).ok()) {
    (void)deform::plan_regions(head, design, false);
  }
  return 0;
}
