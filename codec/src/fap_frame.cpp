#include "m4face/codec/fap_frame.h"
