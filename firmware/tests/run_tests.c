#include <math.h>
#include <stdio.h>

#include "check.h"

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
        {"phases", test_proposed_ctl_phases}, {"math", test_math},
        {"atan2", test_atan2}, {"fmod", test_fmod_two_pi}, {"ceil", test_ceil_u32},
    };
    for (size_t i = 0; i < sizeof suites / sizeof suites[0]; i++) {
        const int before = check_failures();
        const int checks_before = check_count();
        suites[i].run();
        (void)printf("%-10s %4d checks, %d failed\n", suites[i].name, check_count() - checks_before,
                     check_failures() - before);
    }
    return check_summary("core unit tests");
}
