// The oneDNN primitive backend of the conv layers is nn/kernels/conv_primitive_backend.h; this
// name stays for the tests that include it.
#pragma once

#include "nn/kernels/conv_primitive_backend.h"
