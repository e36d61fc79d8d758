/* Links the no_std static library and runs a short simulation through it. */
#include <stdint.h>
#include <stdio.h>

double minicell_no_std_demo(uint32_t nshell, uint32_t sweeps, uint64_t seed);

int main(void) {
    double wb = minicell_no_std_demo(6, 50, 7);
    printf("no_std demo: W_b = %.6f after 50 sweeps\n", wb);
    return wb > 0.0 ? 0 : 1;
}
