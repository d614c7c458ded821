// GitRevision() in a file of its own: the generated header changes with every commit, and
// only this file is then compiled again (the binaries are relinked).
#include "core/json_io.h"
#include "offsite_git_revision.h"

namespace offsite {

const char* GitRevision() { return OFFSITE_GIT_REVISION; }

}  // namespace offsite
