/* contacts_internal.h - the contact observables of a list's pairs
 * (contacts.c); core-internal. */
#ifndef PK_CONTACTS_INTERNAL_H
#define PK_CONTACTS_INTERNAL_H

#include "contacts.h"
#include "neighbors_internal.h"

/* Energy, virial stress and contact count of the pairs of a list valid for
 * p's positions (each pair once, by its owner, in fixed chunks of owners:
 * the same bits for any thread count) into obs; max_force is left as it is.
 * PK_ERR_ALLOC when the chunk sums cannot be allocated. */
int pk_contact_observables_(const pk_particles *p, const pk_box *box, const pk_nlist *nl,
                            pk_observables *obs);

#endif
