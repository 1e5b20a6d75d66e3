# player/interop: into and out of other tools. ARKit blendshape captures (CSV, JSON) as
# FAP streams and back need only fapu/ and codec/; the glTF 2.0 export needs the driver.
set(M4FACE_INTEROP_SOURCES src/arkit.cpp src/arkit_mapping.cpp src/capture_stream.cpp)
if(M4FACE_DRIVE_HAS_ENGINE)
  list(APPEND M4FACE_INTEROP_SOURCES src/gltf_export.cpp src/gltf_rig.cpp)
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
m4face_library(m4face_interop SOURCES ${M4FACE_INTEROP_SOURCES}
  PUBLIC_DEPS m4face_codec m4face_fapu
  PRIVATE_DEPS nlohmann_json::nlohmann_json Eigen3::Eigen)
if(M4FACE_DRIVE_HAS_ENGINE)
  target_link_libraries(m4face_interop PUBLIC m4face_drive PRIVATE PNG::PNG)
endif()
