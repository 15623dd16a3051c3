/* The harness's tally, shared by the core tests (run_tests.c) and the app tests. */
#include "check.h"

#include <math.h>
#include <stdio.h>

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

int check_count(void)
{
    return checks;
}

int check_failures(void)
{
    return failures;
}

int check_summary(const char *name)
{
    (void)printf("%s: %d checks, %d failed\n", name, checks, failures);
    return failures == 0 ? 0 : 1;
}
