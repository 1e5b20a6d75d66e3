# player/drive: the FAP driver (docs/method.md §6). The routing table, visemes and expressions,
# untransmitted-FAP rules, timing and sampling build on fapu/ and codec/ alone; the Driver
# object and OBJ export need the face and deformation engine.
set(M4FACE_DRIVE_CORE routing.cpp high_level.cpp resolver.cpp timing.cpp motion.cpp)
set(M4FACE_DRIVE_ENGINE driver.cpp obj_export.cpp muscles.cpp muscle_default.cpp muscle_files.cpp)
set(M4FACE_DRIVE_HAS_ENGINE OFF)
if(TARGET m4face_deform AND TARGET m4face_face)
  set(M4FACE_DRIVE_HAS_ENGINE ON)
endif()
set(M4FACE_DRIVE_SOURCES)
foreach(s ${M4FACE_DRIVE_CORE})
  list(APPEND M4FACE_DRIVE_SOURCES src/${s})
endforeach()
if(M4FACE_DRIVE_HAS_ENGINE)
  foreach(s ${M4FACE_DRIVE_ENGINE})
    list(APPEND M4FACE_DRIVE_SOURCES src/${s})
  endforeach()
endif()
m4face_library(m4face_drive SOURCES ${M4FACE_DRIVE_SOURCES}
  PUBLIC_DEPS m4face_codec m4face_fapu PRIVATE_DEPS nlohmann_json::nlohmann_json)
if(M4FACE_DRIVE_HAS_ENGINE)
  target_link_libraries(m4face_drive PUBLIC m4face_deform m4face_face)
else()
  # The engine's contracts (header-only structs) are enough for the core.
  target_include_directories(m4face_drive PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/player/deform/include>
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/player/face/include>)
endif()
set(M4FACE_DRIVE_HAS_ENGINE ${M4FACE_DRIVE_HAS_ENGINE} PARENT_SCOPE)
