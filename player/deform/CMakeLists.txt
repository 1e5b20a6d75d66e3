# player/deform: weighted DFFD with Sibson coordinates (CGAL, in src/sibson_cgal.cpp only),
# rigid and hybrid motion, the control-point design and the coefficient cache.
file(GLOB M4FACE_DEFORM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
m4face_library(m4face_deform SOURCES ${M4FACE_DEFORM_SOURCES}
  PUBLIC_DEPS m4face_face m4face_fapu
  PRIVATE_DEPS CGAL::CGAL nlohmann_json::nlohmann_json)
