# assembly — the two commands are `make demo` and `make test`.
CXX      ?= g++
BULLET_CFLAGS := $(shell pkg-config --cflags bullet-float64 2>/dev/null)
BULLET_LIBS   := $(shell pkg-config --libs bullet-float64 2>/dev/null) -lHACD-float64
SHIM_SRC := $(wildcard src/bullet-ffi/c/*.cpp)
SHIM_HDR := $(wildcard src/bullet-ffi/c/*.h src/bullet-ffi/c/*.hpp)
SHIM     := build/libassembly-bullet.so

.PHONY: all setup shim test test-core test-ros demo bench clean

all: shim

setup:
	@scripts/setup

shim: $(SHIM)

$(SHIM): $(SHIM_SRC) $(SHIM_HDR)
	@mkdir -p build
	$(CXX) -O2 -g -std=c++17 -fPIC -shared -Wall -Wno-unused-variable \
	  $(BULLET_CFLAGS) -o $@.tmp.$$$$ $(SHIM_SRC) $(BULLET_LIBS) && mv -f $@.tmp.$$$$ $@

# Runs every suite; the last line is the combined `N passed, N failed'.
test: setup
	@scripts/test-all

demo: setup
	@scripts/assemble

bench: setup
	@scripts/bench all

clean:
	rm -rf build
