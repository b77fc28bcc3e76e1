/* A win64 co-simulation master for the emsopt FMU's DLL, cross-built with mingw-w64 and run
 * under Wine by tests/wine_check.py: it loads binaries/win64/emsopt_fmu.dll, instantiates it
 * on the FMU's resources, and for every step sets the inputs, calls fmi2DoStep and records
 * the outputs, through the FMI 2.0 calls a Windows tool (Simulink, Dymola) makes.
 *
 *   harness.exe DLL GUID RESOURCE_URI IN.bin OUT.bin
 *
 * IN.bin (little-endian, written by wine_check.py):
 *   u32 n_real, n_int, n_out, n_steps; f64 t0, dt;
 *   u32 real VRs[n_real], int VRs[n_int], output VRs[n_out];
 *   then per step: f64 reals[n_real], i32 ints[n_int].
 * OUT.bin: per step, the outputs after fmi2DoStep(t, dt): f64[n_out].
 * Exit status 0 when every call returned fmi2OK; otherwise it names the call and the step. */
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <windows.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef struct {
  void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
  void *(*allocateMemory)(size_t, size_t);
  void (*freeMemory)(void *);
  void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
  fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*Instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                     const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real,
                                      fmi2Boolean, fmi2Real);
typedef fmi2Status (*OneArg)(fmi2Component);
typedef fmi2Status (*SetReal)(fmi2Component, const fmi2ValueReference *, size_t,
                              const fmi2Real *);
typedef fmi2Status (*SetInteger)(fmi2Component, const fmi2ValueReference *, size_t,
                                 const fmi2Integer *);
typedef fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef void (*FreeInstance)(fmi2Component);

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
  va_list ap;
  (void)env;
  fprintf(stderr, "[%s %s %d] ", name ? name : "", category ? category : "", (int)status);
  va_start(ap, message);
  vfprintf(stderr, message ? message : "", ap);
  va_end(ap);
  fputc('\n', stderr);
}

static void *allocate(size_t n, size_t size) { return calloc(n, size); }

static void *need(HMODULE dll, const char *name) {
  void *f = (void *)GetProcAddress(dll, name);
  if (!f) {
    fprintf(stderr, "the DLL does not export %s\n", name);
    exit(2);
  }
  return f;
}

static void read_exact(FILE *f, void *buf, size_t size, size_t n, const char *what) {
  if (n && fread(buf, size, n, f) != n) {
    fprintf(stderr, "IN.bin ends inside %s\n", what);
    exit(2);
  }
}

#define CHECK(call, what, step)                                                  \
  do {                                                                           \
    fmi2Status s_ = (call);                                                      \
    if (s_ != fmi2OK) {                                                          \
      fprintf(stderr, "%s returned %d at step %lu\n", what, (int)s_, (unsigned long)(step)); \
      return 1;                                                                  \
    }                                                                            \
  } while (0)

int main(int argc, char **argv) {
  if (argc != 6) {
    fprintf(stderr, "usage: harness.exe DLL GUID RESOURCE_URI IN.bin OUT.bin\n");
    return 2;
  }
  HMODULE dll = LoadLibraryA(argv[1]);
  if (!dll) {
    fprintf(stderr, "LoadLibrary(%s) failed: error %lu\n", argv[1], GetLastError());
    return 2;
  }
  Instantiate instantiate = (Instantiate)need(dll, "fmi2Instantiate");
  SetupExperiment setup = (SetupExperiment)need(dll, "fmi2SetupExperiment");
  OneArg enter = (OneArg)need(dll, "fmi2EnterInitializationMode");
  OneArg leave = (OneArg)need(dll, "fmi2ExitInitializationMode");
  SetReal set_real = (SetReal)need(dll, "fmi2SetReal");
  SetInteger set_int = (SetInteger)need(dll, "fmi2SetInteger");
  GetReal get_real = (GetReal)need(dll, "fmi2GetReal");
  DoStep do_step = (DoStep)need(dll, "fmi2DoStep");
  OneArg terminate = (OneArg)need(dll, "fmi2Terminate");
  FreeInstance free_instance = (FreeInstance)need(dll, "fmi2FreeInstance");

  FILE *in = fopen(argv[4], "rb");
  FILE *out = fopen(argv[5], "wb");
  if (!in || !out) {
    fprintf(stderr, "cannot open %s or %s\n", argv[4], argv[5]);
    return 2;
  }
  uint32_t head[4];
  double time[2];
  read_exact(in, head, 4, 4, "the header");
  read_exact(in, time, 8, 2, "the header");
  uint32_t n_real = head[0], n_int = head[1], n_out = head[2], n_steps = head[3];
  if (n_real > 64 || n_int > 64 || n_out > 64) {
    fprintf(stderr, "IN.bin names %u/%u/%u variables: more than 64\n", n_real, n_int, n_out);
    return 2;
  }
  fmi2ValueReference vr_real[64], vr_int[64], vr_out[64];
  read_exact(in, vr_real, 4, n_real, "the real VRs");
  read_exact(in, vr_int, 4, n_int, "the integer VRs");
  read_exact(in, vr_out, 4, n_out, "the output VRs");

  fmi2CallbackFunctions cb = {logger, allocate, free, NULL, NULL};
  fmi2Component c = instantiate("wine", fmi2CoSimulation, argv[2], argv[3], &cb, 0, 0);
  if (!c) {
    fprintf(stderr, "fmi2Instantiate returned NULL (resources %s)\n", argv[3]);
    return 1;
  }
  double t = time[0], dt = time[1];
  CHECK(setup(c, 0, 0.0, t, 0, 0.0), "fmi2SetupExperiment", 0);
  CHECK(enter(c), "fmi2EnterInitializationMode", 0);
  CHECK(leave(c), "fmi2ExitInitializationMode", 0);
  double reals[64], outs[64];
  int ints[64];
  for (uint32_t k = 0; k < n_steps; k++) {
    read_exact(in, reals, 8, n_real, "a step's reals");
    read_exact(in, ints, 4, n_int, "a step's integers");
    CHECK(set_real(c, vr_real, n_real, reals), "fmi2SetReal", k);
    CHECK(set_int(c, vr_int, n_int, ints), "fmi2SetInteger", k);
    /* The communication point as FMPy computes it, t0 + k·dt, not a running sum. */
    t = time[0] + (double)k * dt;
    CHECK(do_step(c, t, dt, 1), "fmi2DoStep", k);
    CHECK(get_real(c, vr_out, n_out, outs), "fmi2GetReal", k);
    if (fwrite(outs, 8, n_out, out) != n_out) {
      fprintf(stderr, "cannot write %s\n", argv[5]);
      return 2;
    }
  }
  CHECK(terminate(c), "fmi2Terminate", n_steps);
  free_instance(c);
  fclose(in);
  if (fclose(out) != 0) {
    fprintf(stderr, "cannot write %s\n", argv[5]);
    return 2;
  }
  printf("win64 DLL: %u steps, every fmi2 call returned fmi2OK\n", n_steps);
  return 0;
}
