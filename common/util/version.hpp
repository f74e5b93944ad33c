// The version and commit compiled in (CMake defines DEMLAB_VERSION and DEMLAB_GIT_COMMIT per target);
// the fallbacks keep a target that does not define them building.
#pragma once

#ifndef DEMLAB_VERSION
#define DEMLAB_VERSION "0.0.0"
#endif
#ifndef DEMLAB_GIT_COMMIT
#define DEMLAB_GIT_COMMIT "unknown"
#endif
