/* qmc5883l_regs: register map of the QST QMC5883L 3-axis magnetometer (datasheet QMC5883L rev 1.0, section 9):
 * shared by the driver (qmc5883l.c) and the QEMU boards' register model (firmware/sim/qmc5883l_model.c). */
#ifndef IMUQ_FW_QMC5883L_REGS_H
#define IMUQ_FW_QMC5883L_REGS_H

#define QMC5883L_ADDR 0x0Du /* fixed 7-bit address */

#define QMC5883L_REG_X_LSB 0x00u /* data output X LSB; X MSB, Y LSB/MSB, Z LSB/MSB follow (0x01..0x05) */
#define QMC5883L_REG_STATUS 0x06u
#define QMC5883L_REG_TEMP_LSB 0x07u /* temperature, LSB then MSB (0x08); relative, 100 LSB/degC */
#define QMC5883L_REG_CTRL1 0x09u
#define QMC5883L_REG_CTRL2 0x0Au
#define QMC5883L_REG_SET_RESET 0x0Bu /* SET/RESET period; the datasheet recommends 0x01 */
#define QMC5883L_REG_CHIP_ID 0x0Du   /* reads 0xFF */
#define QMC5883L_CHIP_ID 0xFFu
#define QMC5883L_NREGS 0x0Eu

/* STATUS: DRDY set when a new X/Y/Z set is in the data registers, cleared by reading any data register; OVL set when
 * an axis is out of range (its output clipped to the 16-bit range), cleared by the next measurement in range; DOR
 * set when a measurement was overwritten unread (continuous mode), cleared by reading any data register. */
#define QMC5883L_ST_DRDY 0x01u
#define QMC5883L_ST_OVL 0x02u
#define QMC5883L_ST_DOR 0x04u

/* CTRL1: MODE bits 1:0 (00 standby, 01 continuous), ODR bits 3:2 (10/50/100/200 Hz), RNG bits 5:4 (00 +-2 G,
 * 01 +-8 G), OSR bits 7:6 (512/256/128/64). */
#define QMC5883L_MODE_MASK 0x03u
#define QMC5883L_MODE_STANDBY 0x00u
#define QMC5883L_MODE_CONT 0x01u
#define QMC5883L_ODR_SHIFT 2u
#define QMC5883L_ODR_10HZ 0x00u
#define QMC5883L_ODR_50HZ 0x04u
#define QMC5883L_ODR_100HZ 0x08u
#define QMC5883L_ODR_200HZ 0x0Cu
#define QMC5883L_RNG_2G 0x00u
#define QMC5883L_RNG_8G 0x10u
#define QMC5883L_OSR_512 0x00u

/* CTRL2: SOFT_RST bit 7 (all registers to their defaults), ROL_PNT bit 6 (the read pointer rolls over from 0x06 to
 * 0x00), INT_ENB bit 0 (1: the DRDY pin is disabled). */
#define QMC5883L_CTRL2_SOFT_RST 0x80u
#define QMC5883L_CTRL2_ROL_PNT 0x40u
#define QMC5883L_CTRL2_INT_DIS 0x01u

/* Sensitivity: 12000 LSB/G at +-2 G, 3000 LSB/G at +-8 G (1 G = 100 uT): 120 and 30 counts per uT. */
#define QMC5883L_COUNTS_PER_UT_2G 120u
#define QMC5883L_COUNTS_PER_UT_8G 30u

#endif
