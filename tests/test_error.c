/* Error codes and the thread-local message. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <string.h>

#include "core/error_internal.h"
#include "rebsim/rebsim.h"

static void test_codes_have_text(void **state)
{
    (void)state;
    for (int c = REB_ECANCELED; c <= REB_OK; c++) {
        assert_non_null(reb_strerror(c));
        assert_string_not_equal(reb_strerror(c), "unknown error");
    }
    assert_string_equal(reb_strerror(-999), "unknown error");
}

static void test_message_is_one_line(void **state)
{
    (void)state;
    assert_int_equal(reb__error(REB_EINVAL, "row %d:\nspeed is NaN", 12), REB_EINVAL);
    assert_string_equal(reb_last_error(), "row 12: speed is NaN");
    reb__error_context(REB_EINVAL, "file %s: ", "x.csv");
    assert_string_equal(reb_last_error(), "file x.csv: row 12: speed is NaN");
    reb_clear_error();
    assert_string_equal(reb_last_error(), "");
}

static void test_overflow_checked(void **state)
{
    (void)state;
    assert_null(reb__malloc_array(SIZE_MAX / 2, 4));
    assert_non_null(strstr(reb_last_error(), "overflows"));
}

/* The header macros and the library agree (core.h); reb_free takes library memory and NULL. */
static void test_version_and_free(void **state)
{
    (void)state;
    char want[64];
    snprintf(want, sizeof want, "%d.%d.%d", REBSIM_VERSION_MAJOR, REBSIM_VERSION_MINOR, REBSIM_VERSION_PATCH);
    assert_string_equal(reb_version(), want);
    reb_free(NULL);
    reb_free(reb__malloc_array(16, 8));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_codes_have_text),
        cmocka_unit_test(test_message_is_one_line),
        cmocka_unit_test(test_overflow_checked),
        cmocka_unit_test(test_version_and_free),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
