#include "core/error.h"

namespace offsite {

void ThrowFileError(const std::string& path, const std::string& what) {
  throw Error(path + ": " + what);
}

}  // namespace offsite
