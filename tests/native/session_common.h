/* What the valgrind session programs share: a printing FMI logger, a status check that ends
 * the session with the failing call, and the lookup of an FMI function in the library `lib`.
 * Define SESSION_NAME (a string) before including. */
#ifndef SESSION_COMMON_H
#define SESSION_COMMON_H

#include <stdarg.h>
#include <stdio.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env, (void)instance, (void)category;
    va_list ap;
    va_start(ap, message);
    fprintf(stderr, "[%d] ", (int)status);
    vfprintf(stderr, message, ap);
    fputc('\n', stderr);
    va_end(ap);
}

#define EXPECT(call, want)                                                                          \
    do {                                                                                            \
        fmi2Status s_ = (call);                                                                     \
        if (s_ != (want)) {                                                                         \
            fprintf(stderr, SESSION_NAME ": %s returned %d, expected %d\n", #call, s_, (want));     \
            return 1;                                                                               \
        }                                                                                           \
    } while (0)

#define F(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name)

#endif
