#pragma once
// A fixture for the layering check: a model header that keeps to its layer.

#include "model/forms/other.h"
