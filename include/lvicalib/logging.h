// The only include of glog in the project (STYLE.md section 8): moving to
// ng-log or Abseil logging later changes this file alone.
#pragma once

#include <glog/logging.h>
