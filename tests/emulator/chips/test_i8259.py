"""8259A: initialisation, masks, priorities, EOI forms, register reads."""
from scara86.emulator.chips.i8259 import I8259


def pic(icw4=0x01, base=0x20, level=False):
    p = I8259()
    p.write(0, 0x13 | (0x08 if level else 0))   # ICW1: single, ICW4 needed
    p.write(1, base)                              # ICW2
    p.write(1, icw4)                              # ICW4: 8086 mode
    p.write(1, 0x00)                              # OCW1: nothing masked
    return p


def test_icw_sequence_sets_vector_base_and_clears_mask():
    p = I8259()
    assert not p.initialised
    p.write(0, 0x13)
    p.write(1, 0x48)
    assert not p.initialised                      # ICW4 still expected
    p.write(1, 0x01)
    assert p.initialised and p.vector_base == 0x48 and p.read(1) == 0x00


def test_icw3_expected_when_cascaded():
    p = I8259()
    p.write(0, 0x11)                              # cascade mode, ICW4
    p.write(1, 0x20)
    p.write(1, 0x04)                              # ICW3
    assert not p.initialised
    p.write(1, 0x01)
    assert p.initialised


def test_no_interrupt_before_initialisation():
    p = I8259()
    p.set_irq(0, True)
    assert not p.int_pending


def test_fixed_priority_and_vectors():
    p = pic()
    p.set_irq(5, True)
    p.set_irq(2, True)
    assert p.int_pending
    assert p.acknowledge() == 0x22                # IR2 before IR5
    # IR5 waits: a lower priority than the one in service.
    assert not p.int_pending
    p.write(0, 0x20)                              # non-specific EOI
    assert p.acknowledge() == 0x25


def test_higher_priority_nests_over_lower_in_service():
    p = pic()
    p.set_irq(4, True)
    assert p.acknowledge() == 0x24
    p.set_irq(1, True)
    assert p.int_pending                          # IR1 outranks IR4 in service
    assert p.acknowledge() == 0x21
    assert p.read_irr_isr() == 0                  # IRR read (default)
    p.write(0, 0x0B)                              # OCW3: read ISR
    assert p.read(0) == 0x12                      # IR1 and IR4 in service
    p.write(0, 0x20)                              # non-specific EOI ends the highest: IR1
    assert p.read(0) == 0x10


def test_specific_eoi():
    p = pic()
    p.set_irq(3, True)
    p.set_irq(6, True)
    p.acknowledge()
    p.write(0, 0x0B)
    assert p.read(0) == 0x08
    p.write(0, 0x63)                              # specific EOI, level 3
    assert p.read(0) == 0x00


def test_mask_blocks_and_imr_reads_back():
    p = pic()
    p.write(1, 0x01)                              # mask IR0
    p.set_irq(0, True)
    assert not p.int_pending
    assert p.read(1) == 0x01
    p.write(0, 0x0A)                              # OCW3: read IRR
    assert p.read(0) == 0x01                      # requested, but masked
    p.write(1, 0x00)
    assert p.int_pending


def test_edge_triggered_needs_a_new_rising_edge():
    p = pic()
    p.set_irq(0, True)
    p.acknowledge()
    p.write(0, 0x20)
    assert not p.int_pending                      # still high: no new edge
    p.set_irq(0, False)
    p.set_irq(0, True)
    assert p.int_pending


def test_level_triggered_follows_the_pin():
    p = pic(level=True)
    p.set_irq(3, True)
    assert p.int_pending
    p.set_irq(3, False)
    assert not p.int_pending


def test_spurious_acknowledge_gives_ir7_without_isr():
    p = pic()
    assert p.acknowledge() == 0x27
    p.write(0, 0x0B)
    assert p.read(0) == 0


def test_auto_eoi_leaves_isr_clear():
    p = pic(icw4=0x03)
    p.set_irq(2, True)
    assert p.acknowledge() == 0x22
    p.write(0, 0x0B)
    assert p.read(0) == 0


def test_rotate_on_non_specific_eoi_makes_served_level_lowest():
    p = pic()
    p.set_irq(0, True)
    p.set_irq(1, True)
    assert p.acknowledge() == 0x20
    p.write(0, 0xA0)                              # rotate on non-specific EOI
    p.set_irq(0, False)
    p.set_irq(0, True)                            # IR0 again, now lowest
    assert p.acknowledge() == 0x21


def test_set_priority_command():
    p = pic()
    p.write(0, 0xC4)                              # IR4 lowest, so IR5 highest
    p.set_irq(5, True)
    p.set_irq(0, True)
    assert p.acknowledge() == 0x25


def test_poll_command():
    p = pic()
    p.write(0, 0x0C)                              # OCW3: poll
    assert p.read(0) == 0x00                      # nothing pending
    p.set_irq(6, True)
    p.write(0, 0x0C)
    assert p.read(0) == 0x86
    p.write(0, 0x0B)
    assert p.read(0) == 0x40                      # the poll acknowledged it


def test_special_mask_mode_lets_lower_levels_in():
    p = pic()
    p.set_irq(2, True)
    p.acknowledge()                               # IR2 in service
    p.set_irq(5, True)
    assert not p.int_pending
    p.write(1, 0x04)                              # mask IR2
    p.write(0, 0x68)                              # OCW3: set special mask
    assert p.int_pending
    assert p.acknowledge() == 0x25


def test_int_pin_callback():
    p = pic()
    seen = []
    p.on_int = seen.append
    p.set_irq(1, True)
    p.acknowledge()
    assert seen == [True, False]


def test_register_names_follow_the_initialisation_and_the_command_bits():
    """What the I/O trace calls each access: the name depends on the value and
    on where the ICW sequence stands."""
    p = I8259()
    assert p.register_name(0, "w", 0x13) == "ICW1"
    p.write(0, 0x13)
    assert p.register_name(1, "w", 0x20) == "ICW2"
    p.write(1, 0x20)
    assert p.register_name(1, "w", 0x01) == "ICW4"
    p.write(1, 0x01)
    assert p.register_name(1, "w", 0x00) == "OCW1"
    assert p.register_name(0, "w", 0x20) == "OCW2"
    assert p.register_name(0, "w", 0x0B) == "OCW3"
    assert p.register_name(0, "r", 0) == "IRR"
    p.write(0, 0x0B)                              # OCW3: read ISR
    assert p.register_name(0, "r", 0) == "ISR" and p.register_name(1, "r", 0) == "IMR"


def test_eoi_reports_the_level_it_ended():
    p = pic()
    ended = []
    p.on_eoi = ended.append
    p.set_irq(3, True)
    p.acknowledge()
    p.write(0, 0x20)                              # non-specific EOI
    p.set_irq(5, True)
    p.acknowledge()
    p.write(0, 0x65)                              # specific EOI, level 5
    assert ended == [3, 5] and p.isr == 0
