# ARA firmware: the Arduino Mega 2560 ELF (Debian avr-gcc + arduino-core-avr) and the simavr
# firmware-in-the-loop harness. `make all` is quiet and incremental.
ARDUINO ?= /usr/share/arduino/hardware/arduino/avr
CORE := $(ARDUINO)/cores/arduino
VARIANT := $(ARDUINO)/variants/mega
BUILD := build
MCU := atmega2560

CC_AVR := avr-gcc
CXX_AVR := avr-g++
DEFS := -mmcu=$(MCU) -DF_CPU=16000000L -DARDUINO=10819 -DARDUINO_AVR_MEGA2560 -DARDUINO_ARCH_AVR \
        -DSERIAL_RX_BUFFER_SIZE=128 -DSERIAL_TX_BUFFER_SIZE=256 -DDECIMAL_DIG=__DECIMAL_DIG__
INC := -I$(CORE) -I$(VARIANT) -Iinclude
OPT := -Os -ffunction-sections -fdata-sections -MMD -MP
WARN := -Wall -Wextra -Werror
CFLAGS_AVR := $(DEFS) $(INC) $(OPT) $(WARN) -std=gnu11
CXXFLAGS_AVR := $(DEFS) $(INC) $(OPT) $(WARN) -std=gnu++11 -fno-exceptions -fno-threadsafe-statics \
                -fno-rtti
# The Arduino core is third-party code: same flags, its own warnings not turned into errors.
CORE_WARN := -w

CORE_C := wiring.c wiring_digital.c wiring_analog.c hooks.c
CORE_CXX := main.cpp HardwareSerial.cpp HardwareSerial0.cpp Print.cpp Stream.cpp WString.cpp abi.cpp new.cpp
CORE_OBJ := $(CORE_C:%.c=$(BUILD)/core/%.o) $(CORE_CXX:%.cpp=$(BUILD)/core/%.o)

SRC := src/ara_firmware.cpp src/frame.cpp src/magnet.cpp src/drive.cpp src/imu.cpp
OBJ := $(SRC:src/%.cpp=$(BUILD)/fw/%.o)
ELF := $(BUILD)/ara_firmware.elf
HEX := $(BUILD)/ara_firmware.hex
SIM := $(BUILD)/ara_sim
HOSTLIB := $(BUILD)/libara_host.so

SIM_CFLAGS := -O2 -std=gnu11 -Wall -Wextra -Werror $(shell pkg-config --cflags simavr simavrparts 2>/dev/null || echo -I/usr/include/simavr)
SIM_LIBS := $(shell pkg-config --libs simavr 2>/dev/null || echo -lsimavr) -lelf -lutil -lm -lpthread

.PHONY: all clean size
all: $(ELF) $(HEX) $(SIM) $(HOSTLIB)

$(BUILD)/core/%.o: $(CORE)/%.c
	@mkdir -p $(@D)
	@$(CC_AVR) $(DEFS) $(INC) $(OPT) $(CORE_WARN) -std=gnu11 -c $< -o $@
$(BUILD)/core/%.o: $(CORE)/%.cpp
	@mkdir -p $(@D)
	@$(CXX_AVR) $(DEFS) $(INC) $(OPT) $(CORE_WARN) -std=gnu++11 -fno-exceptions -fno-threadsafe-statics -c $< -o $@
$(BUILD)/libcore.a: $(CORE_OBJ)
	@rm -f $@
	@avr-ar rcs $@ $^

$(BUILD)/fw/%.o: src/%.cpp
	@mkdir -p $(@D)
	@$(CXX_AVR) $(CXXFLAGS_AVR) -c $< -o $@

$(ELF): $(OBJ) $(BUILD)/libcore.a
	@$(CXX_AVR) -mmcu=$(MCU) -Os -Wl,--gc-sections -o $@ $(OBJ) $(BUILD)/libcore.a -lm
	@echo "firmware: $@"
	@avr-size --mcu=$(MCU) -C $@ | grep -E "Program|Data" | sed 's/^/  /'

$(HEX): $(ELF)
	@avr-objcopy -O ihex -R .eeprom $< $@

$(SIM): sim/ara_sim.c sim/plant.h include/ara_protocol.h
	@mkdir -p $(@D)
	@gcc $(SIM_CFLAGS) -o $@ sim/ara_sim.c $(SIM_LIBS)
	@echo "simavr harness: $@"

# The portable modules for the host: tests drive the firmware's own C++ through ctypes.
$(HOSTLIB): test/host_shim.cpp src/frame.cpp src/magnet.cpp src/frame.h src/magnet.h src/config.h include/ara_protocol.h
	@mkdir -p $(@D)
	@g++ -O2 -std=gnu++11 -Wall -Wextra -Werror -shared -fPIC -o $@ test/host_shim.cpp src/frame.cpp src/magnet.cpp

print-%:
	@echo '$($*)'

size: $(ELF)
	@avr-size --mcu=$(MCU) -C $(ELF)

clean:
	rm -rf $(BUILD)

-include $(OBJ:.o=.d) $(CORE_OBJ:.o=.d)
