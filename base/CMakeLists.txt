# base/: the project's vocabulary types (Result, Status, Error), header-only, standard
# library only, so that every module and every program using m4face reports errors the
# same way. m4face::base.
m4face_header_library(m4face_base)
