#include <math.h>
#include <stdio.h>

#include "check.h"

static int checks;
static int failures;

void check_record(bool ok, const char *file, int line, const char *what)
{
    checks++;
    if (!ok) {
        failures++;
        (void)fprintf(stderr, "%s:%d: check failed: %s\n", file, line, what);
    }
}

void check_near_record(double got, double want, double tol, const char *file, int line,
                       const char *what)
{
    checks++;
    if (!(fabs(got - want) <= tol)) {
        failures++;
        (void)fprintf(stderr, "%s:%d: %s = %.9g, want %.9g (tolerance %.3g)\n", file, line, what,
                      got, want, tol);
    }
}

typedef struct {
    const char *name;
    void (*run)(void);
} suite_t;

int main(void)
{
    static const suite_t suites[] = {
        {"kinematic", test_kinematic}, {"limiter", test_limiter}, {"expiry", test_expiry},
        {"wheels", test_wheels},       {"odometry", test_odometry}, {"paths", test_paths},
        {"ring", test_ring},           {"text", test_text},
        {"params", test_param_record},
        {"nn_gains", test_nn_gains},   {"mrac", test_mrac},       {"proposed", test_proposed_ctl},
        {"phases", test_proposed_ctl_phases},
    };
    for (size_t i = 0; i < sizeof suites / sizeof suites[0]; i++) {
        const int before = failures;
        const int checks_before = checks;
        suites[i].run();
        (void)printf("%-10s %4d checks, %d failed\n", suites[i].name, checks - checks_before,
                     failures - before);
    }
    (void)printf("core unit tests: %d checks, %d failed\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
