/* The --can URI of the udpmc backend: GROUP:PORT[:TTL], refused whole when any part is out of range
 * (before any socket is made), and the TTL set on the sending socket: 1 by default (python-can's), 0 keeps
 * every datagram on this host. Opening joins the group but sends nothing. */
#include <errno.h>
#include <netinet/in.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/socket.h>

#include <cmocka.h>

#include "common/vi_error.h"
#include "io/can_link.h"

static void test_bad_uris_are_refused(void **state)
{
    (void)state;
    static const char *const bad[] = {
        "udpmc:239.74.163.2:0",        "udpmc:239.74.163.2:65536",  "udpmc:239.74.163.2:43113:256",
        "udpmc:239.74.163.2:43113:-1", "udpmc:239.74.163.2:43113:", "udpmc:239.74.163.2:43113:1:2",
        "udpmc:239.74.163.2:43113:x",  "udpmc:10.0.0.1:43113",      "udpmc:239.74.163.2:4311x"};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; ++i) {
        vi_can_link link;
        assert_int_equal(vi_can_open(&link, bad[i]), VI_E_ARG);
        assert_int_equal(link.rx_fd, -1);
        assert_int_equal(link.tx_fd, -1);
    }
}

static int ttl_of(const char *uri)
{
    vi_can_link link;
    const int rc = vi_can_open(&link, uri);
    if (rc == VI_E_SYS && (errno == ENODEV || errno == ENETUNREACH)) return -2; /* no multicast route here */
    assert_int_equal(rc, VI_OK);
    int ttl = -1;
    socklen_t len = sizeof ttl;
    assert_int_equal(getsockopt(link.tx_fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, &len), 0);
    vi_can_close(&link);
    return ttl;
}

static void test_ttl_on_the_sending_socket(void **state)
{
    (void)state;
    const int default_ttl = ttl_of("udpmc:239.74.163.2:43199");
    if (default_ttl == -2) skip();
    assert_int_equal(default_ttl, 1);
    assert_int_equal(ttl_of("udpmc:239.74.163.2:43199:0"), 0);
    assert_int_equal(ttl_of("udpmc:239.74.163.2:43199:7"), 7);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_bad_uris_are_refused),
                                       cmocka_unit_test(test_ttl_on_the_sending_socket)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
