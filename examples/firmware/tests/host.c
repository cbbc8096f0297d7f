/* Runs the firmware's C API on the host (check.sh links it with the release staticlib): a
 * 1 cm road step under both axles gives a finite, plausible seat acceleration, single and
 * double precision agree, the state is carried from block to block and settles at the
 * step after 10 s, and refused parameters or sample times return their codes and touch nothing. */
#include <math.h>
#include <stdio.h>
#include <string.h>

enum { STATES = 14, INPUTS = 2, PARAMETERS = 24, BLOCK = 500, BLOCKS = 10 };

int truck_seat_block_f32(const float *params, float dt, float *state,
                         const float (*road)[INPUTS], float *seat_acc);
int truck_seat_block_f64(const double *params, double dt, double *state,
                         const double (*road)[INPUTS], double *seat_acc);

static int failures = 0;

static void check(int ok, const char *what, double value) {
    if (!ok) {
        fprintf(stderr, "firmware host test: %s (%g)\n", what, value);
        failures++;
    }
}

int main(void) {
    static double road64[BLOCK][INPUTS], acc64[BLOCKS][BLOCK], x64[STATES];
    static float road32[BLOCK][INPUTS], acc32[BLOCK], x32[STATES];
    for (int i = 0; i < BLOCK; i++) {
        road64[i][0] = road64[i][1] = 0.01;
        road32[i][0] = road32[i][1] = 0.01f;
    }
    for (int b = 0; b < BLOCKS; b++) {
        check(truck_seat_block_f64(NULL, 0.002, x64, road64, acc64[b]) == 0, "f64 block", b);
    }
    check(truck_seat_block_f32(NULL, 0.002f, x32, road32, acc32) == 0, "f32 block", 0);

    double peak = 0.0, diff = 0.0;
    for (int i = 0; i < BLOCK; i++) {
        check(isfinite(acc64[0][i]), "finite f64 seat acceleration", acc64[0][i]);
        if (fabs(acc64[0][i]) > peak) peak = fabs(acc64[0][i]);
        if (fabs(acc64[0][i] - acc32[i]) > diff) diff = fabs(acc64[0][i] - acc32[i]);
    }
    printf("peak seat acceleration %g m/s^2, f32-f64 %g, end of block 1 %g, 2 %g\n",
           peak, diff, acc64[0][BLOCK - 1], acc64[1][0]);
    check(peak > 0.05 && peak < 20.0, "peak seat acceleration of a 1 cm step", peak);
    check(diff <= 1e-3 * peak, "f32 and f64 seat accelerations differ", diff);
    /* The second block continues the first: no jump at the seam. */
    check(fabs(acc64[1][0] - acc64[0][BLOCK - 1]) < 0.05 * peak, "jump between blocks",
          acc64[1][0] - acc64[0][BLOCK - 1]);
    /* After 10 s every heave (z, zc, z1, z2, zs) is at the step, the pitches (theta,
     * thetac) and the velocities are back to zero. */
    const int heave[7] = {1, 0, 1, 0, 1, 1, 1};
    for (int k = 0; k < STATES; k++) {
        double want = k < 7 && heave[k] ? 0.01 : 0.0;
        check(fabs(x64[k] - want) < 1e-4, "state not settled at the step", x64[k] - want);
    }
    check(fabs(acc64[BLOCKS - 1][BLOCK - 1]) < 1e-2 * peak, "seat still accelerating",
          acc64[BLOCKS - 1][BLOCK - 1]);

    /* Refused inputs return their code and leave the outputs alone. */
    double zeros[PARAMETERS] = {0}, before[STATES], out[BLOCK] = {0};
    memcpy(before, x64, sizeof before);
    check(truck_seat_block_f64(zeros, 0.002, x64, road64, out) == 1, "zero masses accepted", 0);
    check(truck_seat_block_f64(NULL, 0.0, x64, road64, out) == 2, "dt = 0 accepted", 0);
    check(truck_seat_block_f64(NULL, NAN, x64, road64, out) == 2, "dt = NaN accepted", 0);
    check(truck_seat_block_f32(NULL, -1.0f, x32, road32, acc32) == 2, "f32 dt < 0 accepted", 0);
    check(memcmp(before, x64, sizeof before) == 0 && out[0] == 0.0, "refused call wrote", 0);

    if (failures) {
        fprintf(stderr, "firmware host test: %d failures\n", failures);
        return 1;
    }
    printf("firmware host test: ok\n");
    return 0;
}
