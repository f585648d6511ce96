/* Private hooks of the results module (tests only). Not installed.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_IO_RESULTS_INTERNAL_H
#define REB_IO_RESULTS_INTERNAL_H

#include <stddef.h>

#include "rebsim/results.h"

/* The largest MAT level-5 variable in bytes before the file turns into v7.3 (default 2^31 - 1): a
 * test sets a small one to exercise the switch without writing gigabytes. */
void reb__results_set_mat_limit(reb_results *r, size_t bytes);

#endif
