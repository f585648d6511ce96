/* rebsim: library version and the deallocator for memory the library hands out.
 *
 * REBSIM_VERSION_MAJOR / _MINOR / _PATCH give the version of the headers a program was compiled
 * with; reb_version() the version of the library it runs with ("MAJOR.MINOR.PATCH"). A binding can
 * compare the two. The build checks that these macros equal the project version (CMakeLists.txt).
 *
 * Memory that a rebsim function allocates for the caller and documents as "free with reb_free"
 * (e.g. the summary text of reb_pipeline_summary_json) must be released with reb_free, not with the
 * caller's own free(): a binding or program built against another C runtime would otherwise free it
 * on the wrong heap.
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_CORE_H
#define REBSIM_CORE_H

#ifdef __cplusplus
extern "C" {
#endif

#define REBSIM_VERSION_MAJOR 0
#define REBSIM_VERSION_MINOR 1
#define REBSIM_VERSION_PATCH 0

/* Library version, "MAJOR.MINOR.PATCH" (the library's, which may differ from the macros above when
 * a program runs against another build). Never NULL. */
const char *reb_version(void);

/* Free memory that the library allocated for the caller (see the function that hands it out).
 * Accepts NULL. */
void reb_free(void *p);

#ifdef __cplusplus
}
#endif
#endif
