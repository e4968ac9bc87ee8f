# The C example and the bad-input test against the wmr C ABI (include/wmr.h, libwmr.a).
#   make            build paper_loop and bad_input against target/release/libwmr.a
#   make SAN=1      with AddressSanitizer and UndefinedBehaviorSanitizer
#   make check      run both (bad_input prints "N passed, M failed")
# Build the library first: cargo build --release -p wmr-ffi
ROOT ?= ../..
TARGET_DIR ?= $(ROOT)/target
LIB ?= $(TARGET_DIR)/release/libwmr.a
CC ?= cc
CFLAGS ?= -O2 -g -std=c11 -Wall -Wextra -Wpedantic -Werror
ifeq ($(SAN),1)
CFLAGS += -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
LDFLAGS += -fsanitize=address,undefined
endif
LDLIBS = -lpthread -ldl -lm

all: paper_loop bad_input

%: %.c $(ROOT)/include/wmr.h $(LIB)
	$(CC) $(CFLAGS) -I$(ROOT)/include -o $@ $< $(LIB) $(LDFLAGS) $(LDLIBS)

check: all
	./paper_loop paper
	./bad_input

clean:
	rm -f paper_loop bad_input

.PHONY: all check clean
