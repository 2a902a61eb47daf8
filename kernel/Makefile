# Vitis flow for the FPGA kernels (fitness, and the whole GA) (needs AMD Vitis 2022.x+ and a ZCU104 platform; not run in CI).
#   make TARGET=sw_emu        # software emulation xclbin
#   make TARGET=hw_emu        # hardware emulation
#   make TARGET=hw            # bitstream for the board
#   make csim                 # host C simulation with g++ (what CI tests, via the hls_csim backend)
# Then: estimate --backend xrt --params P.yaml ... with `xrt: {xclbin: kernel/build_hw/sgp_fitness.xclbin}`.
TARGET   ?= sw_emu
PLATFORM ?= xilinx_zcu104_base_202220_1
FREQ_MHZ ?= 300
BUILD    := build_$(TARGET)
VPP      ?= v++

VPP_FLAGS := -t $(TARGET) --platform $(PLATFORM) --save-temps --temp_dir $(BUILD)/tmp \
             --hls.clock $(FREQ_MHZ)000000:sgp_fitness -I.

all: $(BUILD)/sgp_fitness.xclbin

# The fitness kernel alone (backend xrt).
$(BUILD)/sgp_fitness.xo: sgp_fitness_hls.cpp sgp_fitness.h
	mkdir -p $(BUILD)
	$(VPP) $(VPP_FLAGS) -c -k sgp_fitness -o $@ sgp_fitness_hls.cpp

# The GA kernel (backend xrt_ga): sgp_ga calls the fitness pipeline, so it is compiled with it.
$(BUILD)/sgp_ga.xo: sgp_ga_hls.cpp sgp_fitness_hls.cpp sgp_ga.h sgp_fitness.h
	mkdir -p $(BUILD)
	$(VPP) $(VPP_FLAGS) --hls.clock $(FREQ_MHZ)000000:sgp_ga -c -k sgp_ga -o $@ sgp_ga_hls.cpp sgp_fitness_hls.cpp

# One xclbin with both kernels: `xrt.xclbin` serves backend xrt and backend xrt_ga.
$(BUILD)/sgp_fitness.xclbin: $(BUILD)/sgp_fitness.xo $(BUILD)/sgp_ga.xo
	$(VPP) $(VPP_FLAGS) -l -o $@ $^
	@echo "xclbin: $@ (emulation: export XCL_EMULATION_MODE=$(TARGET))"

ga: $(BUILD)/sgp_ga.xo

csim: sgp_fitness_hls.cpp sgp_ga_hls.cpp sgp_fitness.h sgp_ga.h ../kernel_host/hls_stream.h
	mkdir -p build_csim
	g++ -std=c++17 -O2 -ffp-contract=off -Wall -Wextra -Wno-unknown-pragmas -Wno-unused-label -I. -I../kernel_host \
	  -c sgp_fitness_hls.cpp -o build_csim/sgp_fitness_hls.o
	g++ -std=c++17 -O2 -ffp-contract=off -Wall -Wextra -Wno-unknown-pragmas -Wno-unused-label -I. -I../kernel_host \
	  -c sgp_ga_hls.cpp -o build_csim/sgp_ga_hls.o
	@echo "compiled for C simulation; the testbenches are test_core's HlsKernel.* and DeviceGa.* tests"

clean:
	rm -rf build_sw_emu build_hw_emu build_hw build_csim

.PHONY: all ga csim clean
