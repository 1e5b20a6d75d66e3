# player/deform: weighted DFFD with Sibson coordinates (CGAL, in src/sibson_cgal.cpp only),
# rigid and hybrid motion, the control-point design and the coefficient cache.
file(GLOB M4FACE_DEFORM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
m4face_library(m4face_deform SOURCES ${M4FACE_DEFORM_SOURCES}
  PUBLIC_DEPS m4face_face m4face_fapu
  PRIVATE_DEPS CGAL::CGAL nlohmann_json::nlohmann_json)
# In the sanitizer build (Debug at -O0, .ci/run's sanitize step) the Sibson coordinates
# are compiled at -O2, still with ASan and UBSan and assertions: at -O0 none of CGAL's
# one-line accessors (Point_3::x, Compute_volume_3, ...) is inlined, and CGAL's natural
# neighbour search took 93 % of a sanitized test's CPU that computes a face's
# coefficients (perf, MuscleDriver.OrbicularisOrisPursesTheLips), most of the tests being
# such. The sanitizers instrument optimised code alike (ASan's manual advises -O1 or
# more); what -O2 drops is checks of values kept in registers, never of memory. This file
# defines no template another file uses, so the Debug link check loses nothing by it.
# The fold guard's two files likewise (src/fold_guard.cpp, src/fold_untangle.cpp): the
# guarded random frames of the sanitized tests spent 35-50 s of CPU each in them at -O0.
# Their templates that other files use are instantiated explicitly at their definitions,
# and a file's own optimisation cannot hide a missing instantiation of a template defined
# in another file (it cannot inline what it does not see), so the link check stays.
if(M4FACE_SANITIZE)
  set_source_files_properties(src/sibson_cgal.cpp src/fold_guard.cpp src/fold_untangle.cpp
    PROPERTIES COMPILE_OPTIONS -O2)
endif()
