// consumer.cpp - the consumer (consumer.c) compiled as C++ (g++ -std=c++11
// -Wall -Wextra -pedantic -Werror): proves the four installed headers are
// C++-clean and link with C linkage. Includes the headers first on their
// own, then the C program.
#include <dctvol.h>
#include <dctvol_render.h>
#include <dctvol_stdio.h>
#include <dctvol_thread.h>

#include "consumer.c"
