/* Links the no_std static library and runs a short simulation through it,
 * once with its own seeded generator and once with a generator of ours. */
#include <stdint.h>
#include <stdio.h>

double minicell_no_std_demo(uint32_t nshell, uint32_t sweeps, uint64_t seed);
double minicell_no_std_demo_with_rng(uint32_t nshell, uint32_t sweeps,
                                     uint64_t (*next_u64)(void *), void *state);

/* The caller's random stream: splitmix64. */
static uint64_t splitmix64(void *state) {
    uint64_t *s = (uint64_t *)state;
    uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

int main(void) {
    double wb = minicell_no_std_demo(6, 50, 7);
    printf("no_std demo: W_b = %.6f after 50 sweeps\n", wb);
    uint64_t state = 7;
    double wb2 = minicell_no_std_demo_with_rng(6, 50, splitmix64, &state);
    printf("no_std demo, caller's RNG: W_b = %.6f after 50 sweeps\n", wb2);
    return wb > 0.0 && wb2 > 0.0 ? 0 : 1;
}
