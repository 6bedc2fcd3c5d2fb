/* The emitted C kernels inside a C++ program: kernels.h declares them extern "C".
 *
 * Build (see Makefile): kernels.c compiled as C (cc -std=c99 -c), this file as C++
 * (c++ -std=c++11 -I<package>), linked together; the same output as main.c.
 *
 * Prints, for one posture of the upper limb at rest, the generalized force tau the
 * muscles must provide and the muscle matrix B (eq. 20: B sigma = tau), with the model's
 * default constants and then with the forearm's mass doubled: a parameter changed at run
 * time, without recompiling.
 */
#include <cstdio>
#include <cstring>
using std::printf; using std::fprintf; using std::memcpy; using std::strcmp;

#include "kernels.h"

static void print_static_terms(const char *label, const double *params)
{
    /* absolute angles phi_S1, phi_S2 (rad), at rest; the support at rest at the origin */
    const double q[UPPER_LIMB_ABSOLUTE_ANGLES_NQ] = {0.3, 1.2};
    const double qd[UPPER_LIMB_ABSOLUTE_ANGLES_NQ] = {0.0, 0.0};
    const double qdd[UPPER_LIMB_ABSOLUTE_ANGLES_NQ] = {0.0, 0.0};
    const double s[UPPER_LIMB_NS] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    double tau[UPPER_LIMB_ABSOLUTE_ANGLES_NQ];
    double B[UPPER_LIMB_ABSOLUTE_ANGLES_NQ * UPPER_LIMB_NSIGMA];
    int i;

    upper_limb_absolute_angles_static_terms(q, qd, qdd, s, params, tau, B);
    printf("%s tau", label);
    for (i = 0; i < UPPER_LIMB_ABSOLUTE_ANGLES_NQ; ++i)
        printf(" %.17g", tau[i]);
    printf("\n%s B", label);
    for (i = 0; i < UPPER_LIMB_ABSOLUTE_ANGLES_NQ * UPPER_LIMB_NSIGMA; ++i)
        printf(" %.17g", B[i]);
    printf("\n");
}

int main(void)
{
    double params[UPPER_LIMB_NP];
    int i, mass = -1;

    memcpy(params, upper_limb_default_params, sizeof params);
    print_static_terms("default", params);
    for (i = 0; i < UPPER_LIMB_NP; ++i)
        if (strcmp(upper_limb_param_names[i], "S2_m") == 0)
            mass = i;
    if (mass < 0) {
        fprintf(stderr, "no parameter S2_m\n");
        return 1;
    }
    params[mass] *= 2.0;
    print_static_terms("heavy", params);
    return 0;
}
