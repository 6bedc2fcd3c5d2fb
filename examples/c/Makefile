# The emitted C kernels in a C and a C++ program. KERNELS is a package folder that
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

static_terms_cpp: main.cpp kernels.o
	$(CXX) $(CXXFLAGS) -I$(KERNELS) -o $@ main.cpp kernels.o -lm

clean:
	rm -f kernels.o static_terms static_terms_cpp

.PHONY: all clean
