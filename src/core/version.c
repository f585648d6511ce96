/* Library version and reb_free (include/rebsim/core.h).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/core.h"

#include <stdlib.h>

#define REB__STR2(x) #x
#define REB__STR(x) REB__STR2(x)

const char *reb_version(void)
{
    return REB__STR(REBSIM_VERSION_MAJOR) "." REB__STR(REBSIM_VERSION_MINOR) "." REB__STR(REBSIM_VERSION_PATCH);
}

void reb_free(void *p) { free(p); }
