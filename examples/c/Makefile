# The emitted C kernels in a C program, also compiled as C++. KERNELS is a package folder that
# `symbio compile` wrote (default: the bundled upper limb's, generated/upper_limb).
KERNELS ?= ../../generated/upper_limb
CC ?= cc
CXX ?= c++
CFLAGS ?= -std=c99 -O2 -Wall -Wextra -Werror
CXXFLAGS ?= -std=c++11 -O2 -Wall -Wextra -Werror

all: static_terms static_terms_cpp

kernels.o: $(KERNELS)/kernels.c $(KERNELS)/kernels.h
	$(CC) $(CFLAGS) -I$(KERNELS) -c -o $@ $(KERNELS)/kernels.c

static_terms: main.c kernels.o
	$(CC) $(CFLAGS) -I$(KERNELS) -o $@ main.c kernels.o -lm

# the same program compiled as C++ (kernels.h declares the kernels extern "C"), linked
# with the kernels compiled as C
static_terms_cpp: main.c kernels.o
	$(CXX) $(CXXFLAGS) -I$(KERNELS) -o $@ -x c++ main.c -x none kernels.o -lm

clean:
	rm -f kernels.o static_terms static_terms_cpp

.PHONY: all clean
