/* libFuzzer entry of one target, chosen at compile time with -DREB_FUZZ_TARGET=name (see
 * CMakeLists.txt, `make fuzz`). SPDX-License-Identifier: GPL-3.0-or-later */
#include <stdio.h>
#include <stdlib.h>

#include "targets.h"

#ifndef REB_FUZZ_TARGET
#error "compile with -DREB_FUZZ_TARGET=<target name>"
#endif
#define REB_STR2(x) #x
#define REB_STR(x) REB_STR2(x)

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static const reb_fuzz_target *target;

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    target = reb_fuzz_find(REB_STR(REB_FUZZ_TARGET));
    if (!target) {
        fprintf(stderr, "rebsim fuzz: no target '%s'\n", REB_STR(REB_FUZZ_TARGET));
        abort();
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    return target->run(data, size);
}
