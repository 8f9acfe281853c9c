/* A minimal FMI 3.0 co-simulation host (the FMI 3.0 twin of fmu_build/c_host/host.c): dlopen the FMU's
 * binary, instantiate, set start values, step, print outputs, free, dlclose.
 *
 *   fmi3_host UNZIPDIR MODEL_IDENTIFIER TOKEN STEPS STEP [r:VR=VALUE | s:VR=TEXT | o:VR] ...
 *
 * r: sets a Float64 and s: a String (value reference VR) in initialization mode; o: adds a Float64 output.
 * Prints one line per step: the time, then each output (%.17g). Exit status 1 on any non-OK call. */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#define MAX_VARS 64

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    fprintf(stderr, "status %d %s: %s\n", (int)status, category ? category : "", message ? message : "");
}

static void *symbol(void *library, const char *name) {
    void *address = dlsym(library, name);
    if (!address) {
        fprintf(stderr, "host: %s not found: %s\n", name, dlerror());
        exit(1);
    }
    return address;
}

static void check(fmi3Status status, const char *call) {
    if (status != fmi3OK) {
        fprintf(stderr, "host: %s returned status %d\n", call, (int)status);
        exit(1);
    }
}

int main(int argc, char **argv) {
    if (argc < 6) {
        fprintf(stderr, "usage: %s UNZIPDIR MODEL_IDENTIFIER TOKEN STEPS STEP [r:VR=VALUE|s:VR=TEXT|o:VR]...\n",
                argv[0]);
        return 2;
    }
    setvbuf(stdout, NULL, _IOLBF, 0);
    const char *unzipdir = argv[1], *identifier = argv[2], *token = argv[3];
    long steps = strtol(argv[4], NULL, 10);
    double step = strtod(argv[5], NULL);
    char path[4096], resources[4096];
    snprintf(path, sizeof path, "%s/binaries/x86_64-linux/%s.so", unzipdir, identifier);
    snprintf(resources, sizeof resources, "%s/resources/", unzipdir);
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "host: dlopen failed: %s\n", dlerror());
        return 1;
    }
    fmi3InstantiateCoSimulationTYPE *instantiate = symbol(library, "fmi3InstantiateCoSimulation");
    fmi3EnterInitializationModeTYPE *enter = symbol(library, "fmi3EnterInitializationMode");
    fmi3ExitInitializationModeTYPE *exit_init = symbol(library, "fmi3ExitInitializationMode");
    fmi3SetFloat64TYPE *set_real = symbol(library, "fmi3SetFloat64");
    fmi3SetStringTYPE *set_string = symbol(library, "fmi3SetString");
    fmi3GetFloat64TYPE *get_real = symbol(library, "fmi3GetFloat64");
    fmi3DoStepTYPE *do_step = symbol(library, "fmi3DoStep");
    fmi3TerminateTYPE *terminate = symbol(library, "fmi3Terminate");
    fmi3FreeInstanceTYPE *free_instance = symbol(library, "fmi3FreeInstance");

    fmi3Instance c = instantiate("fmi3_host", token, resources, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0,
                                 NULL, logger, NULL);
    if (!c) {
        fprintf(stderr, "host: fmi3InstantiateCoSimulation returned NULL\n");
        return 1;
    }
    check(enter(c, fmi3False, 0.0, 0.0, fmi3False, 0.0), "fmi3EnterInitializationMode");
    fmi3ValueReference outputs[MAX_VARS];
    size_t n_outputs = 0;
    for (int i = 6; i < argc; i++) {
        const char *arg = argv[i];
        char *rest;
        fmi3ValueReference vr = (fmi3ValueReference)strtoul(arg + 2, &rest, 10);
        if (arg[0] == 'o' && n_outputs < MAX_VARS) {
            outputs[n_outputs++] = vr;
        } else if (arg[0] == 'r' && *rest == '=') {
            fmi3Float64 value = strtod(rest + 1, NULL);
            check(set_real(c, &vr, 1, &value, 1), "fmi3SetFloat64");
        } else if (arg[0] == 's' && *rest == '=') {
            fmi3String value = rest + 1;
            check(set_string(c, &vr, 1, &value, 1), "fmi3SetString");
        } else {
            fprintf(stderr, "host: bad argument %s\n", arg);
            return 2;
        }
    }
    check(exit_init(c), "fmi3ExitInitializationMode");
    fmi3Float64 values[MAX_VARS];
    for (long k = 0; k < steps; k++) {
        fmi3Boolean event = fmi3False, stop = fmi3False, early = fmi3False;
        fmi3Float64 reached = 0.0;
        check(do_step(c, k * step, step, fmi3True, &event, &stop, &early, &reached), "fmi3DoStep");
        check(get_real(c, outputs, n_outputs, values, n_outputs), "fmi3GetFloat64");
        printf("%.17g", (k + 1) * step);
        for (size_t j = 0; j < n_outputs; j++) printf(" %.17g", values[j]);
        printf("\n");
    }
    check(terminate(c), "fmi3Terminate");
    free_instance(c);
    dlclose(library);
    return 0;
}
