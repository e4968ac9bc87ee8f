# The C++ plugin example against the wmr C ABI.
#   make            build paper_plugin against target/release/libwmr.a
#   make SAN=1      with AddressSanitizer and UndefinedBehaviorSanitizer
# Build the library first: cargo build --release -p wmr-ffi
ROOT ?= ../..
TARGET_DIR ?= $(ROOT)/target
LIB ?= $(TARGET_DIR)/release/libwmr.a
CXX ?= c++
CXXFLAGS ?= -O2 -g -std=c++17 -Wall -Wextra -Wpedantic -Werror
ifeq ($(SAN),1)
CXXFLAGS += -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
LDFLAGS += -fsanitize=address,undefined
endif
LDLIBS = -lpthread -ldl -lm

all: paper_plugin

paper_plugin: main.cpp wmr_controller.hpp $(ROOT)/include/wmr.h $(LIB)
	$(CXX) $(CXXFLAGS) -I$(ROOT)/include -o $@ main.cpp $(LIB) $(LDFLAGS) $(LDLIBS)

clean:
	rm -f paper_plugin

.PHONY: all clean
