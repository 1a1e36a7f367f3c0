/* The JSON pieces of the programs' summaries (common/vi_args.c): strings escaped, non-finite numbers null. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "common/vi_args.h"

static void test_escape(void **state)
{
    (void)state;
    char buf[64];
    assert_string_equal(vi_json_escape(buf, sizeof buf, "udpmc:239.74.163.2:43113"), "udpmc:239.74.163.2:43113");
    assert_string_equal(vi_json_escape(buf, sizeof buf, "a\"b\\c\td"), "a\\\"b\\\\c\\u0009d");
    char small[8];
    assert_string_equal(vi_json_escape(small, sizeof small, "abcdefghij"), "a"); /* truncated, never overrun */
}

static void test_numbers(void **state)
{
    (void)state;
    char buf[32];
    assert_string_equal(vi_json_number(buf, 1.23456, 3), "1.235");
    assert_string_equal(vi_json_number(buf, NAN, 3), "null");
    assert_string_equal(vi_json_number(buf, -INFINITY, 1), "null");
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_escape), cmocka_unit_test(test_numbers)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
